"""Scenes: a TOML file with a camera and meshes (files or procedural primitives).

Everything is validated up front and kept in float64; the renderer makes the
positions camera-relative in float64 before they become float32 on the GPU.
Unknown keys are errors, and every message names the file and the key.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from .camera import Camera
from .errors import culprit
from .settings import Settings, _read_toml

MESH_FORMATS = (".obj", ".ply", ".stl", ".off", ".glb", ".gltf")
EFFECTS = ("ao", "blur", "shading")

_TRANSFORM_KEYS = {"translate", "scale", "rotate", "name"}
# primitive -> {parameter: default}
PRIMITIVES: dict[str, dict[str, Any]] = {
    "plane": {"size": [1.0, 1.0], "subdivisions": 1},
    "box": {"size": [1.0, 1.0, 1.0]},
    "sphere": {"radius": 0.5, "subdivisions": 3},
    "cylinder": {"radius": 0.5, "height": 1.0, "sections": 32},
    "cone": {"radius": 0.5, "height": 1.0, "sections": 32},
    "torus": {"major_radius": 0.5, "minor_radius": 0.15, "sections": 32},
}


@dataclass
class Mesh:
    name: str
    positions: np.ndarray  # (V, 3) float64, world space
    indices: np.ndarray  # (T, 3) uint32
    # (V, 3) float64 world-space vertex normals the file stores, else None (then the
    # shading normals are smoothed by angle: normals.py); the final picture's only
    normals: np.ndarray | None = None

    @property
    def triangle_count(self) -> int:
        return int(self.indices.shape[0])


@dataclass
class Scene:
    camera: Camera
    meshes: list[Mesh]
    effects: tuple[str, ...] = EFFECTS
    light_dir: tuple[float, float, float] = (0.4, 1.0, 0.6)
    settings: dict[str, Any] = field(default_factory=dict)  # per-scene setting defaults
    source: str = "<api>"

    # ----------------------------------------------------------- merged view
    def merged(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """All meshes as one (V,3) float64 position array, one (T,3) uint32 index array
        and the first triangle of each mesh (M+1 offsets)."""
        pos, idx, offsets, base = [], [], [0], 0
        for m in self.meshes:
            pos.append(m.positions)
            idx.append(m.indices.astype(np.int64) + base)
            base += m.positions.shape[0]
            offsets.append(offsets[-1] + m.triangle_count)
        positions = np.concatenate(pos) if pos else np.zeros((0, 3))
        indices = np.concatenate(idx) if idx else np.zeros((0, 3), np.int64)
        return positions, indices.astype(np.uint32), np.array(offsets, dtype=np.int64)

    @property
    def triangle_count(self) -> int:
        return sum(m.triangle_count for m in self.meshes)

    def triangles(self) -> np.ndarray:
        """(T, 3, 3) float64 world-space triangle soup (for the reference)."""
        positions, indices, _ = self.merged()
        return positions[indices]

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        positions, _, _ = self.merged()
        return positions.min(axis=0), positions.max(axis=0)

    def render_settings(self, base: Settings | None = None) -> Settings:
        """``base`` with this scene's ``[settings]`` table applied."""
        return (base or Settings()).replace(_source=f"{self.source}: [settings]", **self.settings)

    @staticmethod
    def from_triangles(
        triangles: np.ndarray, camera: Camera, name: str = "triangles", **kw: Any
    ) -> Scene:
        """A scene from a (T, 3, 3) triangle soup (tests, oracles)."""
        tris = np.asarray(triangles, dtype=np.float64).reshape(-1, 3, 3)
        mesh = _checked_mesh(
            name, tris.reshape(-1, 3), np.arange(tris.shape[0] * 3).reshape(-1, 3), name
        )
        return Scene(camera=camera.validate(), meshes=[mesh], **kw)

    @staticmethod
    def from_arrays(
        positions: Any,
        indices: Any,
        matrices: Any = None,
        *,
        camera: Camera | None = None,
        names: list[str] | None = None,
        effects: tuple[str, ...] = EFFECTS,
        light_dir: tuple[float, float, float] = (0.4, 1.0, 0.6),
        settings: dict[str, Any] | None = None,
        source: str = "<arrays>",
    ) -> Scene:
        """A scene from numpy arrays: what a program that already holds its meshes has.

        ``positions``: one (V, 3) array of real numbers, or a list of them (one per
        mesh); ``indices``: likewise (T, 3) integer triangle indices into that mesh's
        positions; ``matrices``: None (identity), or one 4x4 affine model matrix per
        mesh (a list, or an (M, 4, 4) array), applied to column vectors
        (``world = M @ [x, y, z, 1]``) in float64. ``camera``: a :class:`Camera`;
        None frames the scene as a mesh file opened directly is framed.

        Checked as the file loaders check a mesh, with the same messages: an
        :class:`~wgpu_psrao.errors.InputError` names the array (``positions[1]``,
        ``indices[0]``, ``matrices[2]``) and what is wrong: shape, dtype, NaN or
        infinity, indices out of range, empty. Degenerate triangles are dropped with
        a warning, as for files.
        """
        pos_list, several = _per_mesh(positions, "positions", 2)
        idx_list, _ = _per_mesh(indices, "indices", 2)
        if len(idx_list) != len(pos_list):
            raise culprit("indices", f"{len(idx_list)} arrays for {len(pos_list)} position arrays")
        if matrices is None:
            mat_list = [None] * len(pos_list)
        else:
            mat_list, _ = _per_mesh(matrices, "matrices", 2)
            if len(mat_list) != len(pos_list):
                raise culprit(
                    "matrices", f"{len(mat_list)} matrices for {len(pos_list)} meshes (one each)"
                )
        if names is not None and (
            len(names) != len(pos_list) or not all(isinstance(n, str) for n in names)
        ):
            raise culprit("names", f"must be {len(pos_list)} strings, one per mesh")
        meshes = []
        for i, (pos, idx, mat) in enumerate(zip(pos_list, idx_list, mat_list, strict=True)):
            at = f"[{i}]" if several else ""
            vertices = _real_array(pos, f"positions{at}", (None, 3), "(V, 3)")
            faces = _integer_array(idx, f"indices{at}", (None, 3), "(T, 3)")
            if vertices.shape[0] == 0:
                raise culprit(f"positions{at}", "is empty: a mesh needs vertices")
            name = names[i] if names is not None else f"mesh{i}"
            mesh = _checked_mesh(
                name,
                vertices,
                faces,
                f"mesh{at} ({name})",
                vertices_where=f"positions{at}",
                faces_where=f"indices{at}",
            )
            if mat is not None:
                mesh.positions = _apply_matrix(mesh.positions, _model_matrix(mat, f"matrices{at}"))
                if not np.all(np.isfinite(mesh.positions)):
                    raise culprit(
                        f"matrices{at}", "overflows: the transformed positions are not finite"
                    )
            meshes.append(mesh)
        extra = dict(settings or {})
        if camera is None:
            all_pos = np.concatenate([m.positions for m in meshes])
            camera, radius = _framing(all_pos.min(axis=0), all_pos.max(axis=0), source)
            extra.setdefault("radius", radius)
        elif not isinstance(camera, Camera):
            raise culprit("camera", f"must be a wgpu_psrao.Camera (got {type(camera).__name__})")
        light = _vec3(list(light_dir), "light_dir")
        if np.linalg.norm(light) == 0:
            raise culprit("light_dir", "must not be the zero vector")
        for e in effects:
            if e not in EFFECTS:
                raise culprit("effects", f"unknown effect {e!r} (known: {', '.join(EFFECTS)})")
        scene = Scene(
            camera=camera.validate("camera"),
            meshes=meshes,
            effects=tuple(e for e in EFFECTS if e in effects),
            light_dir=tuple(light),
            settings=extra,
            source=source,
        )
        scene.render_settings()  # validate the per-scene settings now
        return scene


# --------------------------------------------------------------------- loading
def default_scene_path() -> Path:
    return Path(str(resources.files("wgpu_psrao.scenes").joinpath("default.toml")))


def load_scene(path: str | Path | None = None) -> Scene:
    """Load and validate a scene file (the bundled default scene when ``path`` is None)."""
    p = Path(path) if path is not None else default_scene_path()
    if p.suffix.lower() in MESH_FORMATS:
        return _scene_from_mesh_file(p)
    if p.suffix.lower() != ".toml" and p.exists() and not p.is_dir():
        raise culprit(
            str(p),
            f"unsupported scene format '{p.suffix}' (use .toml or a mesh: "
            f"{', '.join(MESH_FORMATS)})",
        )
    data = _read_toml(p)
    return parse_scene(data, str(p), p.parent)


def parse_scene(data: dict, source: str, base_dir: Path) -> Scene:
    _check_keys(data, {"camera", "mesh", "effects", "light", "settings"}, source, "")
    if "camera" not in data:
        raise culprit(source, "missing table [camera]")
    cam = data["camera"]
    if not isinstance(cam, dict):
        raise culprit(f"{source}: camera", "must be a table [camera]")
    _check_keys(cam, {"eye", "target", "up", "fov_y"}, source, "camera.")
    camera = Camera(**{k: cam[k] for k in cam}).validate(f"{source}: camera")

    meshes_raw = data.get("mesh")
    if meshes_raw is None or meshes_raw == []:
        raise culprit(source, "no [[mesh]] entries: a scene needs at least one mesh")
    if not isinstance(meshes_raw, list) or not all(isinstance(m, dict) for m in meshes_raw):
        raise culprit(f"{source}: mesh", "must be an array of tables [[mesh]]")
    meshes = [_parse_mesh(m, f"{source}: mesh[{i}]", base_dir) for i, m in enumerate(meshes_raw)]

    effects = data.get("effects", list(EFFECTS))
    if not isinstance(effects, list) or not all(isinstance(e, str) for e in effects):
        raise culprit(f"{source}: effects", f"must be a list of strings from {list(EFFECTS)}")
    for e in effects:
        if e not in EFFECTS:
            raise culprit(
                f"{source}: effects", f"unknown effect '{e}' (known: {', '.join(EFFECTS)})"
            )
    if len(set(effects)) != len(effects):
        raise culprit(f"{source}: effects", "lists an effect twice")
    effects = tuple(e for e in EFFECTS if e in effects)

    light = data.get("light", {})
    if not isinstance(light, dict):
        raise culprit(f"{source}: light", "must be a table [light]")
    _check_keys(light, {"direction"}, source, "light.")
    light_dir = _vec3(light.get("direction", [0.4, 1.0, 0.6]), f"{source}: light.direction")
    if np.linalg.norm(light_dir) == 0:
        raise culprit(f"{source}: light.direction", "must not be the zero vector")

    settings = data.get("settings", {})
    if not isinstance(settings, dict):
        raise culprit(f"{source}: settings", "must be a table [settings]")
    scene = Scene(camera, meshes, effects, tuple(light_dir), dict(settings), source)
    scene.render_settings()  # validate now, naming the file
    return scene


def _scene_from_mesh_file(p: Path) -> Scene:
    """A mesh file opened directly: frame it with a camera looking at it."""
    mesh = _load_mesh_file(p, str(p))
    camera, radius = _framing(mesh.positions.min(axis=0), mesh.positions.max(axis=0), str(p))
    return Scene(camera, [mesh], source=str(p), settings={"radius": radius})


def _framing(lo: np.ndarray, hi: np.ndarray, where: str) -> tuple[Camera, float]:
    """A camera looking at the box [lo, hi] from above and in front, and an AO radius."""
    center, size = (lo + hi) / 2, float(np.linalg.norm(hi - lo))
    eye = center + np.array([0.35, 0.45, 1.0]) * size * 1.1
    camera = Camera(tuple(eye), tuple(center), (0.0, 1.0, 0.0), 45.0).validate(where)
    return camera, 0.1 * size


def _parse_mesh(m: dict, where: str, base_dir: Path) -> Mesh:
    if ("path" in m) == ("primitive" in m):
        raise culprit(where, "needs exactly one of 'path' (a mesh file) or 'primitive'")
    if "path" in m:
        _check_keys(m, _TRANSFORM_KEYS | {"path"}, where, "")
        if not isinstance(m["path"], str):
            raise culprit(f"{where}.path", "must be a string")
        file = (
            (base_dir / m["path"]).resolve()
            if not Path(m["path"]).is_absolute()
            else Path(m["path"])
        )
        mesh = _load_mesh_file(file, f"{where}.path ({file})")
        name = m.get("name", Path(m["path"]).stem)
    else:
        kind = m["primitive"]
        if not isinstance(kind, str) or kind not in PRIMITIVES:
            raise culprit(
                f"{where}.primitive", f"unknown primitive {kind!r} (known: {', '.join(PRIMITIVES)})"
            )
        params = PRIMITIVES[kind]
        _check_keys(m, _TRANSFORM_KEYS | {"primitive"} | set(params), where, "")
        mesh = _make_primitive(kind, {k: m.get(k, v) for k, v in params.items()}, where)
        name = m.get("name", kind)
    if not isinstance(name, str):
        raise culprit(f"{where}.name", "must be a string")
    positions = _transform(mesh.positions, m, where)
    normals = None
    if mesh.normals is not None:
        # normals transform by the inverse transpose of the linear part: R diag(1/s)
        s, rot, _ = _transform_parts(m, where)
        normals = (mesh.normals / s) @ rot.T
    return Mesh(name, positions, mesh.indices, normals)


def _transform(pos: np.ndarray, m: dict, where: str) -> np.ndarray:
    """scale, then rotate (about x, then y, then z; degrees), then translate; in float64."""
    s, rot, t = _transform_parts(m, where)
    return (pos * s) @ rot.T + t


def _transform_parts(m: dict, where: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The scale (3,), rotation (3, 3) and translation (3,) of a [[mesh]] entry."""
    scale = m.get("scale", 1.0)
    if isinstance(scale, int | float) and not isinstance(scale, bool):
        s = np.full(3, float(scale))
    else:
        s = _vec3(scale, f"{where}.scale")
    if not np.all(np.isfinite(s)) or np.any(s == 0):
        raise culprit(f"{where}.scale", f"must be finite and non-zero (got {scale!r})")
    rx, ry, rz = np.radians(_vec3(m.get("rotate", [0, 0, 0]), f"{where}.rotate"))
    cx, sx, cy, sy, cz, sz = (
        math.cos(rx),
        math.sin(rx),
        math.cos(ry),
        math.sin(ry),
        math.cos(rz),
        math.sin(rz),
    )
    rot_x = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    rot_y = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rot_z = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    t = _vec3(m.get("translate", [0, 0, 0]), f"{where}.translate")
    return s, rot_z @ rot_y @ rot_x, t


def _make_primitive(kind: str, p: dict, where: str) -> Mesh:
    import trimesh.creation as tc

    def num(key: str, lo: float = 0.0) -> float:
        v = p[key]
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) or v <= lo:
            raise culprit(f"{where}.{key}", f"must be a finite number > {lo:g} (got {v!r})")
        return float(v)

    def count(key: str, lo: int, hi: int) -> int:
        v = p[key]
        if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
            raise culprit(f"{where}.{key}", f"must be an integer in [{lo}, {hi}] (got {v!r})")
        return v

    def sizes(key: str, n: int) -> np.ndarray:
        v = p[key]
        arr = (
            np.full(n, float(v)) if isinstance(v, int | float) and not isinstance(v, bool) else None
        )
        if arr is None:
            if (
                not isinstance(v, list)
                or len(v) != n
                or not all(isinstance(x, int | float) and not isinstance(x, bool) for x in v)
            ):
                raise culprit(f"{where}.{key}", f"must be a number or {n} numbers (got {v!r})")
            arr = np.array(v, dtype=np.float64)
        if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
            raise culprit(f"{where}.{key}", f"must be finite and > 0 (got {v!r})")
        return arr

    if kind == "plane":
        sx, sz = sizes("size", 2)
        n = count("subdivisions", 1, 1024)
        g = np.linspace(-0.5, 0.5, n + 1)
        xx, zz = np.meshgrid(g * sx, g * sz, indexing="xy")
        pos = np.stack([xx.ravel(), np.zeros(xx.size), zz.ravel()], axis=1)
        i = np.arange(n)
        a = (i[None, :] + (n + 1) * i[:, None]).ravel()
        b, c, d = a + 1, a + n + 1, a + n + 2
        # counter-clockwise seen from +y
        idx = np.concatenate([np.stack([a, c, b], 1), np.stack([b, c, d], 1)])
        return Mesh(kind, pos, idx.astype(np.uint32))
    if kind == "box":
        tm = tc.box(extents=sizes("size", 3))
    elif kind == "sphere":
        tm = tc.icosphere(subdivisions=count("subdivisions", 0, 7), radius=num("radius"))
    elif kind in ("cylinder", "cone"):
        make = tc.cylinder if kind == "cylinder" else tc.cone
        tm = make(radius=num("radius"), height=num("height"), sections=count("sections", 3, 4096))
        # trimesh builds them along z; stand them up along y like the other primitives
        tm.apply_transform(np.array([[1, 0, 0, 0], [0, 0, 1, 0], [0, -1, 0, 0], [0, 0, 0, 1.0]]))
    else:  # torus
        major, minor = num("major_radius"), num("minor_radius")
        if minor >= major:
            raise culprit(f"{where}.minor_radius", "must be smaller than major_radius")
        n = count("sections", 3, 4096)
        tm = tc.torus(
            major_radius=major, minor_radius=minor, major_sections=n, minor_sections=max(3, n // 2)
        )
        # trimesh's torus lies in the xy plane; stand it on the xz floor
        tm.apply_transform(np.array([[1, 0, 0, 0], [0, 0, 1, 0], [0, -1, 0, 0], [0, 0, 0, 1.0]]))
    return Mesh(
        kind, np.asarray(tm.vertices, dtype=np.float64), np.asarray(tm.faces, dtype=np.uint32)
    )


def _load_mesh_file(path: Path, where: str) -> Mesh:
    import trimesh

    if path.is_dir():
        raise culprit(where, "is a directory, expected a mesh file")
    if not path.exists():
        raise culprit(where, "file not found")
    if path.suffix.lower() not in MESH_FORMATS:
        raise culprit(
            where, f"unsupported mesh format '{path.suffix}' (supported: {', '.join(MESH_FORMATS)})"
        )
    try:
        raw = path.read_bytes()
    except OSError as e:
        raise culprit(where, f"cannot read ({e.strerror})") from None
    _precheck_mesh_bytes(raw, path.suffix.lower(), where)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            vertices, faces, normals = _read_trimesh(trimesh, path)
    except Exception as e:  # trimesh raises many types on malformed files
        text = str(e).splitlines()[0][:160] if str(e) else type(e).__name__
        if "out of bounds" in text:
            raise culprit(where, f"face indices out of range ({text})") from None
        raise culprit(
            where, f"cannot parse mesh: truncated or not a {path.suffix} file ({text})"
        ) from None
    mesh = _checked_mesh(path.stem, vertices, faces, where)
    if normals is not None and normals.shape == vertices.shape and np.isfinite(normals).all():
        mesh.normals = normals
    return mesh


def _read_trimesh(trimesh, path: Path):
    """Vertices, faces and the file's vertex normals (None where it has none) of every
    mesh in the file, with the file's node transforms applied, as one mesh (what
    ``trimesh.load(force="mesh")`` gives, which drops the normals)."""
    loaded = trimesh.load_scene(str(path), process=False)
    verts, faces, normals, base = [], [], [], 0
    for node in loaded.graph.nodes_geometry:
        transform, name = loaded.graph[node]
        g = loaded.geometry.get(name)
        if not isinstance(g, trimesh.Trimesh):
            continue
        t = np.asarray(transform, dtype=np.float64)
        v = np.asarray(g.vertices, dtype=np.float64)
        if not np.array_equal(t, np.eye(4)):
            with np.errstate(all="ignore"):  # a NaN vertex is reported by _checked_mesh
                v = v @ t[:3, :3].T + t[:3, 3]
        verts.append(v)
        faces.append(np.asarray(g.faces, dtype=np.int64) + base)
        base += v.shape[0]
        # trimesh keeps loaded normals in its cache ("vertex_normals"); reading the
        # property instead would compute some for files that have none
        n = g._cache.cache.get("vertex_normals") if "vertex_normals" in g._cache else None
        if n is not None:
            with np.errstate(all="ignore"):
                n = np.asarray(n, np.float64) @ np.linalg.inv(t[:3, :3])
        normals.append(n)
    if not verts:
        return np.zeros((0, 3)), np.zeros((0, 3), np.int64), None
    has = all(n is not None and n.shape == v.shape for n, v in zip(normals, verts, strict=True))
    return np.concatenate(verts), np.concatenate(faces), np.concatenate(normals) if has else None


def _precheck_mesh_bytes(raw: bytes, suffix: str, where: str) -> None:
    """Checks trimesh does not make: clear messages for text that is not text, truncated
    binary STL, and OBJ lines that are cut short (which trimesh may silently skip)."""
    if not raw:
        raise culprit(where, "file is empty")
    if suffix in (".obj", ".off", ".gltf") or (suffix == ".stl" and raw[:5] == b"solid"):
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError:
            if suffix != ".stl":
                raise culprit(where, f"not a text file: binary data in a {suffix} file") from None
            text = None
        if suffix == ".obj" and text is not None:
            _precheck_obj(text, where)
        return
    if suffix == ".stl":
        n = int.from_bytes(raw[80:84], "little") if len(raw) >= 84 else -1
        if n < 0 or len(raw) != 84 + 50 * n:
            raise culprit(
                where,
                f"truncated or not an STL file ({len(raw)} bytes; a binary STL of "
                f"{max(n, 0)} triangles has {84 + 50 * max(n, 0)})",
            )


def _precheck_obj(text: str, where: str) -> None:
    vertices = 0
    for lineno, line in enumerate(text.splitlines(), 1):
        parts = line.split("#", 1)[0].split()
        if not parts:
            continue
        if parts[0] == "v":
            try:
                [float(x) for x in parts[1:4]]
            except ValueError:
                raise culprit(f"{where} line {lineno}", f"bad vertex {line.strip()!r}") from None
            if len(parts) < 4:
                raise culprit(
                    f"{where} line {lineno}", f"a vertex needs 3 coordinates (got {line.strip()!r})"
                )
            vertices += 1
        elif parts[0] == "f":
            if len(parts) < 4:
                raise culprit(
                    f"{where} line {lineno}",
                    f"a face needs 3 or more vertices (got {line.strip()!r})",
                )
            for item in parts[1:]:
                try:
                    i = int(item.split("/")[0])
                except ValueError:
                    raise culprit(f"{where} line {lineno}", f"bad face index {item!r}") from None
                if i == 0 or i > vertices or -i > vertices:
                    raise culprit(
                        f"{where} line {lineno}",
                        f"face index {i} out of range ({vertices} vertices so far)",
                    )


def _checked_mesh(
    name: str,
    vertices: np.ndarray,
    faces: np.ndarray,
    where: str,
    *,
    vertices_where: str | None = None,
    faces_where: str | None = None,
) -> Mesh:
    """The checks every mesh passes, from a file or from arrays; ``vertices_where`` and
    ``faces_where`` name the arrays where they are the caller's (default: ``where``)."""
    v_where, f_where = vertices_where or where, faces_where or where
    if vertices.ndim != 2 or vertices.shape[1] != 3 or faces.ndim != 2 or faces.shape[1] != 3:
        raise culprit(where, "mesh has no triangles")
    if faces.shape[0] == 0:
        raise culprit(f_where, "mesh has no triangles")
    if not np.all(np.isfinite(vertices)):
        bad = int(np.argwhere(~np.isfinite(vertices).all(axis=1))[0, 0])
        raise culprit(v_where, f"vertex {bad} has a NaN or infinite coordinate")
    faces = faces.astype(np.int64)
    if faces.min() < 0 or faces.max() >= vertices.shape[0]:
        raise culprit(
            f_where,
            f"face indices out of range (have {vertices.shape[0]} vertices, "
            f"indices span {faces.min()}..{faces.max()})",
        )
    tri = vertices[faces]
    area2 = np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    keep = area2 > 0.0
    if not keep.all():
        dropped = int((~keep).sum())
        if dropped == faces.shape[0]:
            raise culprit(where, f"all {dropped} triangles are degenerate (zero area)")
        warnings.warn(
            f"{where}: dropped {dropped} degenerate triangle(s) of zero area", stacklevel=3
        )
        faces = faces[keep]
    if faces.shape[0] > np.iinfo(np.uint32).max // 3:
        raise culprit(where, "too many triangles")
    return Mesh(name, vertices, faces.astype(np.uint32))


def _check_keys(d: dict, known: set[str], source: str, prefix: str) -> None:
    for key in d:
        if key not in known:
            raise culprit(
                f"{source}: {prefix}{key}", f"unknown key (known: {', '.join(sorted(known))})"
            )


def _per_mesh(value: Any, where: str, item_ndim: int) -> tuple[list, bool]:
    """One array, or a list (or stacked array) of them, one per mesh: (the list, whether
    there were several)."""
    if isinstance(value, list | tuple):
        if not value:
            raise culprit(where, "is empty: a scene needs at least one mesh")
        try:
            ndims = [np.ndim(v) for v in value]
        except ValueError:  # ragged: a list of arrays of different lengths
            ndims = [item_ndim]
        if all(n == item_ndim for n in ndims):
            return list(value), True
        return [value], False
    if isinstance(value, np.ndarray) and value.ndim == item_ndim + 1:
        if value.shape[0] == 0:
            raise culprit(where, "is empty: a scene needs at least one mesh")
        return list(value), True
    return [value], False


def _as_array(a: Any, where: str, shape: tuple, shape_text: str) -> np.ndarray:
    try:
        arr = np.asarray(a)
    except (TypeError, ValueError) as e:
        raise culprit(where, f"is not an array of numbers ({str(e)[:80]})") from None
    wrong = any(n is not None and arr.shape[i] != n for i, n in enumerate(shape[: arr.ndim]))
    if arr.ndim != len(shape) or wrong:
        raise culprit(where, f"must have shape {shape_text} (got {arr.shape})")
    return arr


def _real_array(a: Any, where: str, shape: tuple, shape_text: str) -> np.ndarray:
    arr = _as_array(a, where, shape, shape_text)
    if arr.dtype.kind not in "fiu":
        raise culprit(where, f"dtype must be a real number type (got {arr.dtype})")
    return arr.astype(np.float64)


def _integer_array(a: Any, where: str, shape: tuple, shape_text: str) -> np.ndarray:
    arr = _as_array(a, where, shape, shape_text)
    if arr.dtype.kind not in "iu":
        raise culprit(where, f"dtype must be an integer type (got {arr.dtype})")
    return arr.astype(np.int64)


def _model_matrix(m: Any, where: str) -> np.ndarray:
    mat = _real_array(m, where, (4, 4), "(4, 4)")
    if not np.all(np.isfinite(mat)):
        raise culprit(where, "has a NaN or infinite entry")
    if not np.array_equal(mat[3], [0.0, 0.0, 0.0, 1.0]):
        raise culprit(where, f"must be affine: last row [0, 0, 0, 1] (got {mat[3].tolist()})")
    if np.linalg.det(mat[:3, :3]) == 0.0:
        raise culprit(where, "is singular (its 3x3 part has determinant 0)")
    return mat


def _apply_matrix(pos: np.ndarray, mat: np.ndarray) -> np.ndarray:
    """world = M @ [p, 1] for each row p, in float64."""
    return pos @ mat[:3, :3].T + mat[:3, 3]


def _vec3(v: Any, where: str) -> np.ndarray:
    if (
        not isinstance(v, list | tuple)
        or len(v) != 3
        or not all(isinstance(x, int | float) and not isinstance(x, bool) for x in v)
    ):
        raise culprit(where, f"must be three numbers (got {v!r})")
    a = np.array(v, dtype=np.float64)
    if not np.all(np.isfinite(a)):
        raise culprit(where, f"must be finite (got {v!r})")
    return a

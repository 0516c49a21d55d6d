"""A small 3D renderer over pyglet's OpenGL 3.3 bindings: shaded triangles and lines from
numpy arrays, shaded capsules drawn by instancing, an orbit camera, and the geometry a ball
game needs (capsules along bones, spheres, discs, ground quads). Knows nothing of any sport.

Every frame's triangles are built with numpy (vectorised over all of them at once) into one
interleaved float32 array and uploaded in one buffer call; capsules are one row per capsule
(its two ends, radius and colour) and the vertex shader places one shared unit capsule on
each, so a limb costs the CPU 11 floats. The number of draw calls does not grow with the
number of players.
"""

from __future__ import annotations

import ctypes
import math

import numpy as np

_SHADE = """
uniform mat4 view_proj;
uniform float lit;
out vec4 v_colour;
// one light from above and in front; lit = 0 draws the colour as it is (lines, the HUD's plot)
vec4 shaded(vec4 colour, vec3 normal) {
    vec3 light = normalize(vec3(0.35, 0.85, 0.4));
    float shade = mix(1.0, 0.45 + 0.55 * max(dot(normalize(normal), light), 0.0), lit);
    return vec4(colour.rgb * shade, colour.a);
}
"""

VERTEX_SHADER = """#version 330 core
in vec3 position;
in vec3 normal;
in vec4 colour;
""" + _SHADE + """
void main() {
    gl_Position = view_proj * vec4(position, 1.0);
    v_colour = shaded(colour, normal);
}
"""

# A capsule is every point within `radius` of the segment from end_a to end_b. `corner` is a
# vertex of the unit capsule (capsule_mesh): a unit vector in the bone's frame (z along the
# bone) and the end it hangs from (w: 0 end_a, 1 end_b); that unit vector is also its normal.
CAPSULE_VERTEX_SHADER = """#version 330 core
in vec4 corner;
in vec3 end_a;
in vec3 end_b;
in float radius;
in vec4 colour;
""" + _SHADE + """
void main() {
    vec3 axis = end_b - end_a;
    float len = length(axis);
    vec3 z = len > 1e-9 ? axis / len : vec3(0.0, 1.0, 0.0);
    vec3 helper = abs(z.y) < 0.9 ? vec3(0.0, 1.0, 0.0) : vec3(1.0, 0.0, 0.0);
    vec3 x = normalize(cross(helper, z));
    vec3 y = cross(z, x);
    vec3 normal = corner.x * x + corner.y * y + corner.z * z;
    gl_Position = view_proj * vec4(mix(end_a, end_b, corner.w) + radius * normal, 1.0);
    v_colour = shaded(colour, normal);
}
"""

FRAGMENT_SHADER = """#version 330 core
in vec4 v_colour;
out vec4 out_colour;
void main() { out_colour = v_colour; }
"""

STRIDE = 10  # floats per vertex: position 3, normal 3, colour 4
CAPSULE_STRIDE = 11  # floats per capsule: end_a 3, end_b 3, radius 1, colour 4


def perspective(fov_y_degrees: float, aspect: float, near: float, far: float) -> np.ndarray:
    f = 1.0 / math.tan(math.radians(fov_y_degrees) / 2)
    m = np.zeros((4, 4))
    m[0, 0], m[1, 1] = f / aspect, f
    m[2, 2], m[2, 3] = (far + near) / (near - far), 2 * far * near / (near - far)
    m[3, 2] = -1.0
    return m


def orthographic(width: float, height: float) -> np.ndarray:
    """Pixels (0..width, 0..height, bottom-left origin) to clip space."""
    m = np.eye(4)
    m[0, 0], m[1, 1], m[2, 2] = 2 / width, 2 / height, -1.0
    m[0, 3], m[1, 3] = -1.0, -1.0
    return m


def look_at(eye: np.ndarray, target: np.ndarray, up=(0.0, 1.0, 0.0)) -> np.ndarray:
    f = target - eye
    f = f / np.linalg.norm(f)
    s = np.cross(f, up)
    s = s / np.linalg.norm(s)
    u = np.cross(s, f)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = s, u, -f
    m[:3, 3] = -m[:3, :3] @ eye
    return m


class OrbitCamera:
    """Looks at `target` from `distance` away, `yaw` degrees round the vertical (0: from +Z)
    and `pitch` degrees above the ground."""

    def __init__(self, target, distance: float, yaw: float, pitch: float, fov: float = 45.0):
        self.target = np.asarray(target, np.float64)
        self.distance, self.yaw, self.pitch, self.fov = distance, yaw, pitch, fov

    def eye(self) -> np.ndarray:
        y, p = math.radians(self.yaw), math.radians(self.pitch)
        return self.target + self.distance * np.array([math.cos(p) * math.sin(y), math.sin(p),
                                                       math.cos(p) * math.cos(y)])

    def orbit(self, d_yaw: float, d_pitch: float) -> None:
        self.yaw = (self.yaw + d_yaw) % 360.0
        self.pitch = min(85.0, max(5.0, self.pitch + d_pitch))

    def zoom(self, factor: float) -> None:
        self.distance = min(80.0, max(3.0, self.distance * factor))

    def matrix(self, aspect: float) -> np.ndarray:
        return perspective(self.fov, aspect, 0.1, 200.0) @ look_at(self.eye(), self.target)

    def project(self, points: np.ndarray, width: int, height: int) -> np.ndarray:
        """World points (N, 3) to pixels (N, 2), origin bottom-left (as the framebuffer)."""
        p = np.asarray(points, np.float64).reshape(-1, 3)
        clip = np.c_[p, np.ones(len(p))] @ self.matrix(width / height).T
        ndc = clip[:, :2] / clip[:, 3:4]
        return np.column_stack([(ndc[:, 0] + 1) * width / 2, (ndc[:, 1] + 1) * height / 2])


class FramingCamera(OrbitCamera):
    """An orbit camera that keeps a set of points in frame (a broadcast camera): it eases
    its target to their middle and its distance to the nearest that shows them all with
    `margin` around, within [min_distance, max_distance]; the easing halves the gap every
    `half_life` seconds."""

    def __init__(self, yaw: float, pitch: float, fov: float, margin: float, min_distance: float, max_distance: float,
                 half_life: float):
        super().__init__((0.0, 1.0, 0.0), max_distance, yaw, pitch, fov)
        self.margin, self.min_distance, self.max_distance, self.half_life = margin, min_distance, max_distance, half_life

    def fitting(self, points: np.ndarray, aspect: float) -> tuple[np.ndarray, float]:
        """(target, distance) that frame `points` (N, 3): the middle of their box (from the
        ground up), as far as their spread along the camera's right and their height need."""
        y = math.radians(self.yaw)
        right = np.array([math.cos(y), 0.0, -math.sin(y)])
        across = points @ right
        lo, hi = points.min(axis=0), points.max(axis=0)
        half_v = math.tan(math.radians(self.fov) / 2)
        wide = (across.max() - across.min()) / 2 + self.margin
        tall = (hi[1] - min(lo[1], 0.0)) / 2 + self.margin
        distance = max(wide / (half_v * aspect), tall / half_v)
        target = 0.5 * (lo + hi)
        target[1] = 0.5 * (hi[1] + min(lo[1], 0.0))   # from the ground up
        return target, min(self.max_distance, max(self.min_distance, distance))

    def frame(self, points: np.ndarray, dt: float, aspect: float, snap: bool = False) -> None:
        """Ease towards framing `points` over `dt` seconds (at once with `snap`)."""
        target, distance = self.fitting(np.asarray(points, np.float64).reshape(-1, 3), aspect)
        k = 1.0 if snap else 1.0 - 0.5 ** (dt / self.half_life)
        self.target = self.target + (target - self.target) * k
        self.distance += (distance - self.distance) * k


# -- geometry: (N, STRIDE) float32 vertex rows ---------------------------------------
def _rows(positions, normals, colours) -> np.ndarray:
    n = positions.shape[0]
    out = np.empty((n, STRIDE), np.float32)
    out[:, 0:3], out[:, 3:6] = positions, normals
    out[:, 6:10] = np.broadcast_to(colours, (n, 4)) if np.ndim(colours) == 1 else colours
    return out


# A unit box from z = 0 to 1, x and y in [-0.5, 0.5]: 12 triangles with their face normals.
_CORNERS = np.array([[x, y, z] for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (0.0, 1.0)])
_FACES = [((0, 1, 3, 2), (-1, 0, 0)), ((4, 6, 7, 5), (1, 0, 0)), ((0, 4, 5, 1), (0, -1, 0)),
          ((2, 3, 7, 6), (0, 1, 0)), ((0, 2, 6, 4), (0, 0, -1)), ((1, 5, 7, 3), (0, 0, 1))]
_BOX_INDEX = np.array([q[i] for q, _ in _FACES for i in (0, 1, 2, 0, 2, 3)])
_BOX_NORMAL = np.repeat(np.array([n for _, n in _FACES], np.float64), 6, axis=0)
_BOX = _CORNERS[_BOX_INDEX]                                 # (36, 3)


def boxes(a: np.ndarray, b: np.ndarray, width, colours) -> np.ndarray:
    """Boxes from points a (N, 3) to b (N, 3), `width` thick (scalar or (N,)); colours
    (4,) or (N, 4). Degenerate (zero-length) segments give flat boxes, never NaN."""
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    n = a.shape[0]
    axis = b - a
    length = np.linalg.norm(axis, axis=1)
    z = np.where(length[:, None] > 1e-9, axis / np.maximum(length, 1e-9)[:, None], [0.0, 1.0, 0.0])
    helper = np.where(np.abs(z[:, 1:2]) < 0.9, [[0.0, 1.0, 0.0]], [[1.0, 0.0, 0.0]])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    y = np.cross(z, x)
    w = np.broadcast_to(np.asarray(width, np.float64), (n,))
    frame = np.stack([x * w[:, None], y * w[:, None], z * length[:, None]], axis=1)   # (N, 3, 3)
    pos = np.einsum("vk,nkj->nvj", _BOX, frame) + a[:, None, :]
    nrm = np.einsum("vk,nkj->nvj", _BOX_NORMAL, np.stack([x, y, z], axis=1))
    cols = np.repeat(np.broadcast_to(np.asarray(colours, np.float64), (n, 4))[:, None], 36, axis=1)
    return _rows(pos.reshape(-1, 3), nrm.reshape(-1, 3), cols.reshape(-1, 4))


def capsule_mesh(segments: int = 10, cap_rings: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """The unit capsule: (corners (V, 4), triangle indices (T, 3)). A corner is a unit vector
    in the bone's frame (z along the bone) and the end it hangs from (0 or 1): rings from
    end a's pole to the equator hang from a (z <= 0), from the equator to b's pole from b
    (z >= 0), and the band between the two equators is the side. Every corner is therefore
    exactly the radius from the bone, and its unit vector is the surface's normal."""
    phi = np.linspace(-np.pi / 2, 0.0, cap_rings + 1)
    rows = [(np.sin(p), np.cos(p), 0.0) for p in phi] + [(-np.sin(p), np.cos(p), 1.0) for p in phi[::-1]]
    theta = np.linspace(0.0, 2 * np.pi, segments + 1)
    corners = np.array([[ring * np.cos(t), ring * np.sin(t), z, end] for z, ring, end in rows for t in theta])
    width = segments + 1
    quads = [(r * width + k, (r + 1) * width + k, (r + 1) * width + k + 1, r * width + k + 1)
             for r in range(len(rows) - 1) for k in range(segments)]
    # counter-clockwise seen from outside (rows run towards +z, columns round it counter-clockwise)
    tris = np.array([(q[0], q[2], q[1]) for q in quads] + [(q[0], q[3], q[2]) for q in quads], np.uint32)
    return corners, tris


def capsules(a: np.ndarray, b: np.ndarray, radius, colours) -> np.ndarray:
    """Capsule rows (N, CAPSULE_STRIDE) from points a (N, 3) to b (N, 3), `radius` (scalar or
    (N,)), colours (4,) or (N, 4), for `Renderer.draw_capsules`. a == b is a sphere."""
    a = np.asarray(a, np.float64).reshape(-1, 3)
    n = a.shape[0]
    out = np.empty((n, CAPSULE_STRIDE), np.float32)
    out[:, 0:3], out[:, 3:6] = a, np.asarray(b, np.float64).reshape(-1, 3)
    out[:, 6] = np.broadcast_to(np.asarray(radius, np.float64), (n,))
    out[:, 7:11] = np.broadcast_to(np.asarray(colours, np.float64), (n, 4))
    return out


def _icosphere(levels: int) -> np.ndarray:
    t = (1 + 5 ** 0.5) / 2
    v = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t), (0, 1, -t),
         (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2),
         (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5), (2, 4, 11),
         (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    tris = np.array([[v[i] for i in face] for face in f], np.float64)
    tris /= np.linalg.norm(tris, axis=2, keepdims=True)
    for _ in range(levels):
        a, b, c = tris[:, 0], tris[:, 1], tris[:, 2]
        ab, bc, ca = [(p + q) / np.linalg.norm(p + q, axis=1, keepdims=True) for p, q in ((a, b), (b, c), (c, a))]
        tris = np.concatenate([np.stack(t, 1) for t in ((a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca))])
    return tris.reshape(-1, 3)


_SPHERE = _icosphere(2)


def spheres(centres: np.ndarray, radius: float, colour) -> np.ndarray:
    c = np.asarray(centres, np.float64).reshape(-1, 3)
    pos = (_SPHERE[None] * radius + c[:, None]).reshape(-1, 3)
    return _rows(pos, np.tile(_SPHERE, (c.shape[0], 1)), np.asarray(colour, np.float64))


def discs(centres: np.ndarray, radius, colour, segments: int = 20) -> np.ndarray:
    """Flat discs on the plane y = centre's y, facing up (shadows, spots)."""
    c = np.asarray(centres, np.float64).reshape(-1, 3)
    r = np.broadcast_to(np.asarray(radius, np.float64), (c.shape[0],))
    a = np.linspace(0, 2 * np.pi, segments + 1)
    ring = np.column_stack([np.cos(a), np.zeros_like(a), np.sin(a)])
    tri = np.stack([np.zeros((segments, 3)), ring[1:], ring[:-1]], axis=1).reshape(-1, 3)   # (3s, 3)
    pos = (tri[None] * r[:, None, None] + c[:, None]).reshape(-1, 3)
    return _rows(pos, np.tile([0.0, 1.0, 0.0], (pos.shape[0], 1)), np.asarray(colour, np.float64))


def quads(corners: np.ndarray, colour) -> np.ndarray:
    """Quads from (N, 4, 3) corners in order round the edge, lit as facing +Y."""
    q = np.asarray(corners, np.float64).reshape(-1, 4, 3)
    tri = q[:, [0, 1, 2, 0, 2, 3]].reshape(-1, 3)
    return _rows(tri, np.tile([0.0, 1.0, 0.0], (tri.shape[0], 1)), np.asarray(colour, np.float64))


def polyline(points: np.ndarray, colour) -> np.ndarray:
    """Line-segment vertex pairs of a polyline (for `Renderer.draw(..., lines=True)`)."""
    p = np.asarray(points, np.float64).reshape(-1, 3)
    pairs = np.stack([p[:-1], p[1:]], axis=1).reshape(-1, 3)
    return _rows(pairs, np.zeros_like(pairs), np.asarray(colour, np.float64))


class Renderer:
    """Two shaders over dynamic buffers. `draw(rows, matrix)` draws a frame's triangles (or
    lines) with a view-projection matrix, `draw_capsules(rows, matrix)` its capsules; both
    depth-tested, and lit unless asked otherwise."""

    def __init__(self):
        from pyglet import gl
        from pyglet.graphics.shader import Shader, ShaderProgram

        self.gl = gl
        self.program = ShaderProgram(Shader(VERTEX_SHADER, "vertex"), Shader(FRAGMENT_SHADER, "fragment"))
        self.vao, self.vbo = gl.GLuint(), gl.GLuint()
        gl.glGenVertexArrays(1, self.vao)
        gl.glGenBuffers(1, self.vbo)
        gl.glBindVertexArray(self.vao)
        gl.glBindBuffer(gl.GL_ARRAY_BUFFER, self.vbo)
        self._attributes(self.program, (("position", 3, 0), ("normal", 3, 3), ("colour", 4, 6)), STRIDE, 0)
        gl.glBindVertexArray(0)
        self._capacity = 0
        self._capsule_setup(ShaderProgram(Shader(CAPSULE_VERTEX_SHADER, "vertex"), Shader(FRAGMENT_SHADER, "fragment")))

    def _attributes(self, program, layout, stride: int, divisor: int) -> None:
        """Point the bound buffer's float attributes (name, size, offset in floats) at `program`'s
        inputs; divisor 1: one value per instance."""
        gl = self.gl
        for name, size, offset in layout:
            loc = gl.glGetAttribLocation(program.id, name.encode())
            gl.glEnableVertexAttribArray(loc)
            gl.glVertexAttribPointer(loc, size, gl.GL_FLOAT, gl.GL_FALSE, stride * 4, ctypes.c_void_p(offset * 4))
            gl.glVertexAttribDivisor(loc, divisor)

    def _capsule_setup(self, program) -> None:
        """The unit capsule's corners and triangles, uploaded once; a buffer of capsule rows."""
        gl = self.gl
        self.capsule_program = program
        corners, tris = capsule_mesh()
        self.capsule_indices = int(tris.size)
        self.capsule_vao = gl.GLuint()
        mesh, index, self.capsule_vbo = gl.GLuint(), gl.GLuint(), gl.GLuint()
        gl.glGenVertexArrays(1, self.capsule_vao)
        for buffer in (mesh, index, self.capsule_vbo):
            gl.glGenBuffers(1, buffer)
        gl.glBindVertexArray(self.capsule_vao)
        data = np.ascontiguousarray(corners, np.float32)
        gl.glBindBuffer(gl.GL_ARRAY_BUFFER, mesh)
        gl.glBufferData(gl.GL_ARRAY_BUFFER, data.nbytes, data.ctypes.data_as(ctypes.c_void_p), gl.GL_STATIC_DRAW)
        self._attributes(program, (("corner", 4, 0),), 4, 0)
        gl.glBindBuffer(gl.GL_ARRAY_BUFFER, self.capsule_vbo)
        self._attributes(program, (("end_a", 3, 0), ("end_b", 3, 3), ("radius", 1, 6), ("colour", 4, 7)),
                         CAPSULE_STRIDE, 1)
        order = np.ascontiguousarray(tris, np.uint32)
        gl.glBindBuffer(gl.GL_ELEMENT_ARRAY_BUFFER, index)   # recorded in the VAO
        gl.glBufferData(gl.GL_ELEMENT_ARRAY_BUFFER, order.nbytes, order.ctypes.data_as(ctypes.c_void_p), gl.GL_STATIC_DRAW)
        gl.glBindVertexArray(0)
        self._capsule_capacity = 0

    def _upload(self, vbo, data: np.ndarray, capacity: int) -> int:
        """`data` into `vbo`, grown (to twice what is needed) when it does not fit; the capacity."""
        gl = self.gl
        gl.glBindBuffer(gl.GL_ARRAY_BUFFER, vbo)
        if data.nbytes > capacity:
            capacity = data.nbytes * 2
            gl.glBufferData(gl.GL_ARRAY_BUFFER, capacity, None, gl.GL_DYNAMIC_DRAW)
        gl.glBufferSubData(gl.GL_ARRAY_BUFFER, 0, data.nbytes, data.ctypes.data_as(ctypes.c_void_p))
        return capacity

    def _begin(self, program, matrix: np.ndarray, lit: bool, depth: bool, blend: bool) -> None:
        gl = self.gl
        for flag, on in ((gl.GL_DEPTH_TEST, depth), (gl.GL_BLEND, blend)):
            (gl.glEnable if on else gl.glDisable)(flag)
        gl.glBlendFunc(gl.GL_SRC_ALPHA, gl.GL_ONE_MINUS_SRC_ALPHA)
        program.use()
        program["view_proj"] = tuple(np.asarray(matrix, np.float64).T.ravel())  # column-major
        program["lit"] = 1.0 if lit else 0.0

    def _end(self, program) -> None:
        self.gl.glBindVertexArray(0)
        program.stop()
        self.gl.glDisable(self.gl.GL_DEPTH_TEST)

    def draw(self, rows: np.ndarray, matrix: np.ndarray, lines: bool = False, lit: bool = True,
             depth: bool = True, blend: bool = True) -> None:
        """Triangles (or lines); blend=False for opaque ones (filling without blending is cheaper)."""
        gl = self.gl
        if rows.shape[0] == 0:
            return
        data = np.ascontiguousarray(rows, np.float32)
        self._capacity = self._upload(self.vbo, data, self._capacity)
        self._begin(self.program, matrix, lit, depth, blend)
        gl.glBindVertexArray(self.vao)
        gl.glDrawArrays(gl.GL_LINES if lines else gl.GL_TRIANGLES, 0, data.shape[0])
        self._end(self.program)

    def draw_capsules(self, rows: np.ndarray, matrix: np.ndarray) -> None:
        """Capsule rows (`capsules`), opaque, lit and depth-tested: one instanced draw; their
        back faces are culled (the unit capsule's triangles turn counter-clockwise outside)."""
        gl = self.gl
        if rows.shape[0] == 0:
            return
        data = np.ascontiguousarray(rows, np.float32)
        self._capsule_capacity = self._upload(self.capsule_vbo, data, self._capsule_capacity)
        self._begin(self.capsule_program, matrix, True, True, False)
        gl.glEnable(gl.GL_CULL_FACE)
        gl.glBindVertexArray(self.capsule_vao)
        gl.glDrawElementsInstanced(gl.GL_TRIANGLES, self.capsule_indices, gl.GL_UNSIGNED_INT, None, data.shape[0])
        gl.glDisable(gl.GL_CULL_FACE)
        self._end(self.capsule_program)

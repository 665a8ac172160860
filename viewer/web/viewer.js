// The pointvis viewer page: WebGL2, no dependencies. Served by `pointvis view` (src/viewer/), or
// inlined into index.html by `pointvis view --export` (then window.POINTVIS_STATIC is set and the
// data come from data/*.js script files, which a file:// page may load where fetch() is refused).
//
// Cameras follow pointvis's camera JSON (include/pointvis/camera.h): OpenCV frame (+x right, +y
// down, +z forward), world_to_camera = [R t; 0 0 0 1] row-major, pixel (i, j) covers
// [i, i+1) x [j, j+1). The page's own view is such a camera with the canvas's drawing-buffer size,
// square pixels and the principal point at the centre, in the frame of the positions the server
// sends (the cloud's local frame: world = position + the scene's `origin`). Live visibility sends it
// as it is; "Save camera" writes it in world coordinates, as camera files are, and "Load camera"
// reads one such.
//
// Every per-point array (positions, colours, normals, scalars, bit masks) is in the server's
// progressive order. Each chunk has GPU buffers of its own (drawn as it arrives, no copy of the
// whole cloud), and bit masks are read in the vertex shader at the chunk's first index plus
// gl_VertexID. The server publishes the scene in stages (viewer.h, ViewerStage): the page polls
// /api/scene and loads each chunk, then the normals, as they appear.

const STATIC = !!window.POINTVIS_STATIC;
const MASK_TEXTURE_WIDTH = 4096;  // bytes per row of a bit-mask texture
const DIM_FACTOR = 0.3;           // hidden points' colour = colour * DIM_FACTOR
const FRUSTUM_COLOR = [1.0, 0.78, 0.16];
const SELECTED_FRUSTUM_COLOR = [0.3, 0.86, 1.0];
const UNIFORM_COLOR = [0.86, 0.84, 0.8];
const MASK_COLORS = { set: [1.0, 0.6, 0.15], unset: [0.32, 0.42, 0.55] };

// ---- data --------------------------------------------------------------------------------------

/// Bytes of one API route ("points/0/positions"), from the server or the exported script files.
async function loadBytes(route) {
  if (!STATIC) {
    const r = await fetch("/api/" + route);
    if (!r.ok) throw new Error(`/api/${route}: ${r.status} ${await r.text()}`);
    return { buffer: await r.arrayBuffer(), headers: r.headers };
  }
  const text = await loadStaticEntry(route);
  const r = await fetch("data:application/octet-stream;base64," + text);
  return { buffer: await r.arrayBuffer(), headers: new Headers() };
}

async function loadSceneDescription() {
  if (!STATIC) {
    const r = await fetch("/api/scene");
    if (!r.ok) throw new Error(`/api/scene: ${r.status}`);
    return r.json();
  }
  return JSON.parse(await loadStaticEntry("scene"));
}

function loadStaticEntry(key) {
  return new Promise((resolve, reject) => {
    const script = document.createElement("script");
    script.src = "data/" + key.replaceAll("/", "_") + ".js";
    script.onload = () => {
      const store = window.POINTVIS_DATA || {};
      const value = store[key];
      delete store[key];
      script.remove();
      if (value === undefined) reject(new Error(script.src + " did not define " + key));
      else resolve(value);
    };
    script.onerror = () => reject(new Error("cannot load " + script.src));
    document.head.appendChild(script);
  });
}

// ---- small linear algebra (column-major 4x4 for WebGL, plain arrays for 3-vectors) ---------------

const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
const scale = (a, s) => [a[0] * s, a[1] * s, a[2] * s];
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const length = (a) => Math.sqrt(dot(a, a));
const normalize = (a) => scale(a, 1 / (length(a) || 1));

/// Rodrigues: v rotated by `angle` radians about the unit `axis` (right-handed).
function rotate(v, axis, angle) {
  const c = Math.cos(angle), s = Math.sin(angle);
  return add(add(scale(v, c), scale(cross(axis, v), s)), scale(axis, dot(axis, v) * (1 - c)));
}

/// Rotation matrix rows (right, down, forward) <-> unit quaternion [w, x, y, z].
function quatFromRows(r, d, f) {
  // m[i][j] = row i: r, d, f
  const m = [r, d, f];
  const trace = m[0][0] + m[1][1] + m[2][2];
  let q;
  if (trace > 0) {
    const s = Math.sqrt(trace + 1) * 2;
    q = [0.25 * s, (m[2][1] - m[1][2]) / s, (m[0][2] - m[2][0]) / s, (m[1][0] - m[0][1]) / s];
  } else if (m[0][0] > m[1][1] && m[0][0] > m[2][2]) {
    const s = Math.sqrt(1 + m[0][0] - m[1][1] - m[2][2]) * 2;
    q = [(m[2][1] - m[1][2]) / s, 0.25 * s, (m[0][1] + m[1][0]) / s, (m[0][2] + m[2][0]) / s];
  } else if (m[1][1] > m[2][2]) {
    const s = Math.sqrt(1 + m[1][1] - m[0][0] - m[2][2]) * 2;
    q = [(m[0][2] - m[2][0]) / s, (m[0][1] + m[1][0]) / s, 0.25 * s, (m[1][2] + m[2][1]) / s];
  } else {
    const s = Math.sqrt(1 + m[2][2] - m[0][0] - m[1][1]) * 2;
    q = [(m[1][0] - m[0][1]) / s, (m[0][2] + m[2][0]) / s, (m[1][2] + m[2][1]) / s, 0.25 * s];
  }
  const n = Math.hypot(...q);
  return q.map((x) => x / n);
}

function rowsFromQuat(q) {
  const [w, x, y, z] = q;
  return [
    [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
    [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
    [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
  ];
}

function slerp(a, b, t) {
  let d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
  if (d < 0) { b = b.map((x) => -x); d = -d; }
  if (d > 0.9995) {
    const q = a.map((x, i) => x + (b[i] - x) * t);
    const n = Math.hypot(...q);
    return q.map((x) => x / n);
  }
  const theta = Math.acos(d), s = Math.sin(theta);
  const wa = Math.sin((1 - t) * theta) / s, wb = Math.sin(t * theta) / s;
  return a.map((x, i) => x * wa + b[i] * wb);
}

// ---- the view: a camera in pointvis's conventions ------------------------------------------------

/// eye, and the rows of R (right, down, forward) in world coordinates; `distance` to the orbit
/// target along forward; vertical field of view.
class View {
  constructor() {
    this.eye = [0, 0, 1];
    this.right = [1, 0, 0];
    this.down = [0, -1, 0];
    this.forward = [0, 0, -1];
    this.distance = 1;
    this.fovY = (40 * Math.PI) / 180;
  }
  target() { return add(this.eye, scale(this.forward, this.distance)); }
  lookAt(eye, target, up) {
    this.eye = eye.slice();
    this.forward = normalize(sub(target, eye));
    let r = cross(this.forward, up);
    if (length(r) < 1e-9) r = cross(this.forward, Math.abs(this.forward[0]) < 0.9 ? [1, 0, 0] : [0, 1, 0]);
    this.right = normalize(r);
    this.down = cross(this.forward, this.right);
    this.distance = length(sub(target, eye));
  }
  setRows(eye, r, d, f) {
    this.eye = eye.slice();
    this.right = normalize(r);
    this.down = normalize(d);
    this.forward = normalize(f);
  }
  /// Orbit about the target: yaw about the world's up, pitch about the camera's right axis.
  orbit(yaw, pitch, up) {
    const t = this.target();
    const turn = (axis, angle) => {
      const offset = rotate(sub(this.eye, t), axis, angle);
      const f = rotate(this.forward, axis, angle);
      return { eye: add(t, offset), r: rotate(this.right, axis, angle), d: rotate(this.down, axis, angle), f };
    };
    let s = turn(up, yaw);
    this.setRows(s.eye, s.r, s.d, s.f);
    s = turn(this.right, pitch);
    // Stop short of looking straight along the up axis, where yaw would spin the image.
    if (Math.abs(dot(s.f, up)) < 0.995) this.setRows(s.eye, s.r, s.d, s.f);
  }
  pan(dxWorld, dyWorld) {
    const move = add(scale(this.right, -dxWorld), scale(this.down, -dyWorld));
    this.eye = add(this.eye, move);
  }
  zoom(factor, minDistance) {
    const t = this.target();
    this.distance = Math.max(this.distance * factor, minDistance);
    this.eye = sub(t, scale(this.forward, this.distance));
  }
  /// Camera JSON (intrinsics form) for a drawing buffer of width x height pixels.
  cameraJson(width, height) {
    const f = height / 2 / Math.tan(this.fovY / 2);
    const R = [this.right, this.down, this.forward];
    const t = R.map((row) => -dot(row, this.eye));
    return {
      width, height, fx: f, fy: f, cx: width / 2, cy: height / 2,
      world_to_camera: [...R[0], t[0], ...R[1], t[1], ...R[2], t[2], 0, 0, 0, 1],
    };
  }
  /// WebGL view matrix (camera looks down -z, +y up): diag(1, -1, -1) * world_to_camera.
  glViewMatrix() {
    const [r, d, f] = [this.right, this.down, this.forward];
    const e = this.eye;
    // column-major
    return new Float32Array([
      r[0], -d[0], -f[0], 0,
      r[1], -d[1], -f[1], 0,
      r[2], -d[2], -f[2], 0,
      -dot(r, e), dot(d, e), dot(f, e), 1,
    ]);
  }
}

/// The camera of a camera JSON object as {eye, rows, fovY}; the look-at form too.
function parseCameraJson(c, up) {
  if (!Number.isFinite(c.width) || !Number.isFinite(c.height)) throw new Error("camera JSON needs width and height");
  if (Array.isArray(c.eye) && Array.isArray(c.target)) {
    const v = new View();
    v.lookAt(c.eye, c.target, c.up || up);
    return { eye: v.eye, right: v.right, down: v.down, forward: v.forward, fovY: ((c.fov_y_deg || 40) * Math.PI) / 180 };
  }
  const m = c.world_to_camera;
  if (!Array.isArray(m) || m.length !== 16 || !Number.isFinite(c.fy)) throw new Error("camera JSON needs fy and world_to_camera (16 numbers) or eye and target");
  const R = [[m[0], m[1], m[2]], [m[4], m[5], m[6]], [m[8], m[9], m[10]]];
  const t = [m[3], m[7], m[11]];
  // eye = -R^T t
  const eye = [0, 1, 2].map((j) => -(R[0][j] * t[0] + R[1][j] * t[1] + R[2][j] * t[2]));
  return { eye, right: R[0], down: R[1], forward: R[2], fovY: 2 * Math.atan(c.height / 2 / c.fy) };
}

// ---- WebGL ---------------------------------------------------------------------------------------

const POINT_VS = `#version 300 es
precision highp float; precision highp int; precision highp usampler2D;
in vec3 a_position; in vec3 a_color; in vec3 a_normal; in float a_scalar;
uniform mat4 u_view, u_proj;
uniform float u_size_world, u_px_per_unit;
uniform int u_color_mode;  // 0 uniform, 1 rgb, 2 scalar, 3 given mask, 4 height
uniform vec2 u_range; uniform vec3 u_up; uniform vec3 u_uniform_color, u_mask_set, u_mask_unset;
uniform sampler2D u_colormap;
uniform usampler2D u_dim_mask, u_given_mask;
uniform bool u_dim, u_normal_light;
uniform float u_dim_factor;
uniform int u_first;  // the chunk's first point in the progressive order
out vec3 v_color;
bool bit_of(usampler2D t, int id) {
  int b = id >> 3;
  uint byte_value = texelFetch(t, ivec2(b & ${MASK_TEXTURE_WIDTH - 1}, b / ${MASK_TEXTURE_WIDTH}), 0).r;
  return ((byte_value >> uint(id & 7)) & 1u) == 1u;
}
vec3 ramp(float x) { return texture(u_colormap, vec2(clamp(x, 0.0, 1.0) * (255.0 / 256.0) + 0.5 / 256.0, 0.5)).rgb; }
void main() {
  vec4 p = u_view * vec4(a_position, 1.0);
  gl_Position = u_proj * p;
  gl_PointSize = clamp(u_size_world * u_px_per_unit / max(-p.z, 1e-9), 1.0, 64.0);
  float span = max(u_range.y - u_range.x, 1e-30);
  vec3 c = u_uniform_color;
  if (u_color_mode == 1) c = a_color;
  else if (u_color_mode == 2) c = ramp((a_scalar - u_range.x) / span);
  else if (u_color_mode == 3) c = bit_of(u_given_mask, u_first + gl_VertexID) ? u_mask_set : u_mask_unset;
  else if (u_color_mode == 4) c = ramp((dot(a_position, u_up) - u_range.x) / span);
  if (u_normal_light) {
    vec3 n = mat3(u_view) * a_normal;
    float l = length(n) > 0.0 ? abs(dot(normalize(n), normalize(-p.xyz))) : 1.0;
    c *= 0.25 + 0.75 * l;
  }
  if (u_dim && !bit_of(u_dim_mask, u_first + gl_VertexID)) c *= u_dim_factor;
  v_color = c;
}`;

const POINT_FS = `#version 300 es
precision highp float;
in vec3 v_color;
out vec4 color;
void main() {
  vec2 d = gl_PointCoord * 2.0 - 1.0;
  if (dot(d, d) > 1.0) discard;
  color = vec4(v_color, 1.0);
}`;

const QUAD_VS = `#version 300 es
out vec2 v_uv;
void main() {
  vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
  v_uv = p;
  gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}`;

// Eye-dome lighting (Boucheny 2009, as Potree and CloudCompare use it): each pixel darkens by how
// far its log depth lies behind its neighbours', so shape reads without normals; empty pixels
// next to points become a thin dark outline.
const COMPOSITE_FS = `#version 300 es
precision highp float;
in vec2 v_uv;
uniform sampler2D u_color, u_depth;
uniform vec2 u_texel;
uniform float u_near, u_far, u_strength, u_radius;
uniform bool u_edl;
uniform vec3 u_bg_top, u_bg_bottom;
out vec4 color;
float log_depth(vec2 uv) {
  float d = texture(u_depth, uv).r;
  if (d >= 1.0) return 0.0;
  float z = d * 2.0 - 1.0;
  float linear = 2.0 * u_near * u_far / (u_far + u_near - z * (u_far - u_near));
  return log2(linear) + 64.0;  // > 0 for every depth the projection keeps; 0 = empty
}
void main() {
  vec3 bg = mix(u_bg_bottom, u_bg_top, v_uv.y);
  float d = log_depth(v_uv);
  vec3 c = d == 0.0 ? bg : texture(u_color, v_uv).rgb;
  if (u_edl) {
    float sum = 0.0;
    for (int i = 0; i < 8; ++i) {
      float a = float(i) * 0.78539816;
      float n = log_depth(v_uv + vec2(cos(a), sin(a)) * u_texel * u_radius);
      if (n != 0.0) sum += d == 0.0 ? 100.0 : max(0.0, d - n);
    }
    c *= exp(-sum / 8.0 * 300.0 * u_strength);
  }
  color = vec4(c, 1.0);
}`;

const LINE_VS = `#version 300 es
in vec3 a_position;
uniform mat4 u_view, u_proj;
void main() { gl_Position = u_proj * u_view * vec4(a_position, 1.0); }`;

const LINE_FS = `#version 300 es
precision highp float;
uniform vec3 u_color;
out vec4 color;
void main() { color = vec4(u_color, 1.0); }`;

function compile(gl, vs, fs) {
  const program = gl.createProgram();
  for (const [type, source] of [[gl.VERTEX_SHADER, vs], [gl.FRAGMENT_SHADER, fs]]) {
    const s = gl.createShader(type);
    gl.shaderSource(s, source);
    gl.compileShader(s);
    if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error("shader: " + gl.getShaderInfoLog(s));
    gl.attachShader(program, s);
  }
  gl.linkProgram(program);
  if (!gl.getProgramParameter(program, gl.LINK_STATUS)) throw new Error("program: " + gl.getProgramInfoLog(program));
  const uniforms = {};
  const n = gl.getProgramParameter(program, gl.ACTIVE_UNIFORMS);
  for (let i = 0; i < n; ++i) {
    const name = gl.getActiveUniform(program, i).name;
    uniforms[name] = gl.getUniformLocation(program, name);
  }
  return { program, uniforms, attribute: (name) => gl.getAttribLocation(program, name) };
}

/// Viridis, from its published key colours (matplotlib), linearly interpolated to 256 entries.
function viridis() {
  const keys = [[68, 1, 84], [72, 40, 120], [62, 74, 137], [49, 104, 142], [38, 130, 142], [31, 158, 137],
    [53, 183, 121], [109, 205, 89], [180, 222, 44], [253, 231, 37]];
  const out = new Uint8Array(256 * 4);
  for (let i = 0; i < 256; ++i) {
    const x = (i / 255) * (keys.length - 1), k = Math.min(Math.floor(x), keys.length - 2), t = x - k;
    for (let c = 0; c < 3; ++c) out[4 * i + c] = Math.round(keys[k][c] * (1 - t) + keys[k + 1][c] * t);
    out[4 * i + 3] = 255;
  }
  return out;
}

class Renderer {
  constructor(canvas, pointCount) {
    const gl = canvas.getContext("webgl2", { antialias: false, preserveDrawingBuffer: true });
    if (!gl) throw new Error("this browser has no WebGL2");
    this.gl = gl;
    this.canvas = canvas;
    this.points = compile(gl, POINT_VS, POINT_FS);
    this.composite = compile(gl, QUAD_VS, COMPOSITE_FS);
    this.lines = compile(gl, LINE_VS, LINE_FS);
    this.count = pointCount;
    this.loaded = 0;   // points of the chunks loaded (a prefix of the progressive order)
    this.chunks = [];  // {begin, count, vao, position, color, normal, scalar}: buffers of one chunk each
    this.hasColors = false;
    this.hasNormals = false;
    this.scalarValues = null;
    this.lineBuffer = gl.createBuffer();
    this.lineVao = gl.createVertexArray();
    gl.bindVertexArray(this.lineVao);
    gl.bindBuffer(gl.ARRAY_BUFFER, this.lineBuffer);
    gl.enableVertexAttribArray(this.lines.attribute("a_position"));
    gl.vertexAttribPointer(this.lines.attribute("a_position"), 3, gl.FLOAT, false, 0, 0);
    gl.bindVertexArray(null);
    this.lineCount = 0;
    const maskRows = Math.max(1, Math.ceil(Math.ceil(pointCount / 8) / MASK_TEXTURE_WIDTH));
    this.maskBytes = MASK_TEXTURE_WIDTH * maskRows;
    this.dimMask = this.maskTexture(maskRows);
    this.givenMask = this.maskTexture(maskRows);
    this.colormap = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_2D, this.colormap);
    gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA8, 256, 1, 0, gl.RGBA, gl.UNSIGNED_BYTE, viridis());
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.LINEAR);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.LINEAR);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE);
    this.target = null;
  }
  /// A buffer holding `data`, bound to attribute `name` of the chunk's vertex array.
  chunkAttribute(chunk, name, data, size, type, normalized) {
    const gl = this.gl, loc = this.points.attribute(name);
    const b = gl.createBuffer();
    gl.bindVertexArray(chunk.vao);
    gl.bindBuffer(gl.ARRAY_BUFFER, b);
    gl.bufferData(gl.ARRAY_BUFFER, data, gl.STATIC_DRAW);
    if (loc >= 0) {
      gl.enableVertexAttribArray(loc);
      gl.vertexAttribPointer(loc, size, type, normalized, 0, 0);
    }
    gl.bindVertexArray(null);
    return b;
  }
  maskTexture(rows) {
    const gl = this.gl, t = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_2D, t);
    gl.pixelStorei(gl.UNPACK_ALIGNMENT, 1);
    gl.texImage2D(gl.TEXTURE_2D, 0, gl.R8UI, MASK_TEXTURE_WIDTH, rows, 0, gl.RED_INTEGER, gl.UNSIGNED_BYTE,
      new Uint8Array(MASK_TEXTURE_WIDTH * rows));
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
    return t;
  }
  uploadMask(texture, bits) {
    const gl = this.gl, padded = new Uint8Array(this.maskBytes);
    padded.set(new Uint8Array(bits).subarray(0, this.maskBytes));
    gl.bindTexture(gl.TEXTURE_2D, texture);
    gl.pixelStorei(gl.UNPACK_ALIGNMENT, 1);
    gl.texSubImage2D(gl.TEXTURE_2D, 0, 0, 0, MASK_TEXTURE_WIDTH, this.maskBytes / MASK_TEXTURE_WIDTH, gl.RED_INTEGER,
      gl.UNSIGNED_BYTE, padded);
  }
  /// Chunk k (points begin .. begin + count of the progressive order), in buffers of its own.
  addChunk(k, begin, count, positions, colors) {
    const gl = this.gl;
    if (k !== this.chunks.length || begin !== this.loaded) throw new Error(`chunk ${k} at ${begin} arrived out of order`);
    const chunk = { begin, count, vao: gl.createVertexArray(), normal: null, scalar: null };
    chunk.position = this.chunkAttribute(chunk, "a_position", new Float32Array(positions), 3, gl.FLOAT, false);
    chunk.color = colors ? this.chunkAttribute(chunk, "a_color", new Uint8Array(colors), 3, gl.UNSIGNED_BYTE, true) : null;
    this.hasColors ||= !!colors;
    if (this.scalarValues)
      chunk.scalar = this.chunkAttribute(chunk, "a_scalar", this.scalarValues.subarray(begin, begin + count), 1, gl.FLOAT, false);
    this.chunks.push(chunk);
    this.loaded = begin + count;
  }
  /// Forgets every chunk (their buffers too), so that they load again from chunk 0.
  dropChunks() {
    const gl = this.gl;
    for (const chunk of this.chunks) {
      for (const b of [chunk.position, chunk.color, chunk.normal, chunk.scalar]) if (b) gl.deleteBuffer(b);
      gl.deleteVertexArray(chunk.vao);
    }
    this.chunks = [];
    this.loaded = 0;
    this.hasColors = false;
    this.hasNormals = false;
  }
  setChunkNormals(k, normals) {
    const chunk = this.chunks[k];
    if (chunk.normal) this.gl.deleteBuffer(chunk.normal);
    chunk.normal = this.chunkAttribute(chunk, "a_normal", new Int8Array(normals), 3, this.gl.BYTE, true);
    this.hasNormals = this.chunks.every((c) => c.normal);
  }
  /// One float per point of the progressive order (at least the chunks loaded).
  setScalars(values) {
    this.scalarValues = new Float32Array(values);  // kept for the chunks still to come
    for (const chunk of this.chunks) {
      if (chunk.scalar) this.gl.deleteBuffer(chunk.scalar);
      chunk.scalar = this.chunkAttribute(chunk, "a_scalar", this.scalarValues.subarray(chunk.begin, chunk.begin + chunk.count), 1, this.gl.FLOAT, false);
    }
  }
  setLines(vertices) {
    const gl = this.gl;
    gl.bindBuffer(gl.ARRAY_BUFFER, this.lineBuffer);
    gl.bufferData(gl.ARRAY_BUFFER, new Float32Array(vertices), gl.DYNAMIC_DRAW);
    this.lineCount = vertices.length / 3;
  }
  ensureTarget(width, height) {
    const gl = this.gl;
    if (this.target && this.target.width === width && this.target.height === height) return this.target;
    if (this.target) {
      gl.deleteFramebuffer(this.target.fbo);
      gl.deleteTexture(this.target.color);
      gl.deleteTexture(this.target.depth);
    }
    const texture = (internal, format, type, filter) => {
      const t = gl.createTexture();
      gl.bindTexture(gl.TEXTURE_2D, t);
      gl.texImage2D(gl.TEXTURE_2D, 0, internal, width, height, 0, format, type, null);
      gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, filter);
      gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, filter);
      gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE);
      gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE);
      return t;
    };
    const color = texture(gl.RGBA8, gl.RGBA, gl.UNSIGNED_BYTE, gl.NEAREST);
    const depth = texture(gl.DEPTH_COMPONENT32F, gl.DEPTH_COMPONENT, gl.FLOAT, gl.NEAREST);
    const fbo = gl.createFramebuffer();
    gl.bindFramebuffer(gl.FRAMEBUFFER, fbo);
    gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, color, 0);
    gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.DEPTH_ATTACHMENT, gl.TEXTURE_2D, depth, 0);
    if (gl.checkFramebufferStatus(gl.FRAMEBUFFER) !== gl.FRAMEBUFFER_COMPLETE) throw new Error("framebuffer incomplete");
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    this.target = { width, height, fbo, color, depth };
    return this.target;
  }
  /// o: {view, proj, near, far, pxPerUnit, sizeWorld, colorMode, range, up, lighting, dim, frusta: [{start, count, color}]}
  // Each [sampler uniform, texture] pair on texture unit 0, 1, ... in order, for the program in use.
  bindTextures(pairs) {
    const gl = this.gl;
    pairs.forEach(([location, texture], unit) => {
      gl.activeTexture(gl.TEXTURE0 + unit);
      gl.bindTexture(gl.TEXTURE_2D, texture);
      gl.uniform1i(location, unit);
    });
  }

  draw(o) {
    const gl = this.gl, w = this.canvas.width, h = this.canvas.height;
    const t = this.ensureTarget(w, h);
    gl.bindFramebuffer(gl.FRAMEBUFFER, t.fbo);
    gl.viewport(0, 0, w, h);
    gl.clearColor(0, 0, 0, 0);
    gl.clearDepth(1);
    gl.enable(gl.DEPTH_TEST);
    gl.depthFunc(gl.LESS);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    const P = this.points, u = P.uniforms;
    gl.useProgram(P.program);
    gl.uniformMatrix4fv(u.u_view, false, o.view);
    gl.uniformMatrix4fv(u.u_proj, false, o.proj);
    gl.uniform1f(u.u_size_world, o.sizeWorld);
    gl.uniform1f(u.u_px_per_unit, o.pxPerUnit);
    gl.uniform1i(u.u_color_mode, o.colorMode);
    gl.uniform2f(u.u_range, o.range[0], o.range[1]);
    gl.uniform3fv(u.u_up, o.up);
    gl.uniform3fv(u.u_uniform_color, UNIFORM_COLOR);
    gl.uniform3fv(u.u_mask_set, MASK_COLORS.set);
    gl.uniform3fv(u.u_mask_unset, MASK_COLORS.unset);
    gl.uniform1i(u.u_dim, o.dim ? 1 : 0);
    gl.uniform1f(u.u_dim_factor, DIM_FACTOR);
    gl.uniform1i(u.u_normal_light, o.lighting === "normals" && this.hasNormals ? 1 : 0);
    this.bindTextures([[u.u_colormap, this.colormap], [u.u_dim_mask, this.dimMask], [u.u_given_mask, this.givenMask]]);
    // Attributes without a buffer in a chunk read a constant (locations of -1 were compiled out).
    if (P.attribute("a_color") >= 0) gl.vertexAttrib3f(P.attribute("a_color"), 1, 1, 1);
    if (P.attribute("a_normal") >= 0) gl.vertexAttrib3f(P.attribute("a_normal"), 0, 0, 0);
    if (P.attribute("a_scalar") >= 0) gl.vertexAttrib1f(P.attribute("a_scalar"), 0);
    for (const chunk of this.chunks) {
      gl.uniform1i(u.u_first, chunk.begin);
      gl.bindVertexArray(chunk.vao);
      gl.drawArrays(gl.POINTS, 0, chunk.count);
    }
    gl.bindVertexArray(null);

    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    gl.viewport(0, 0, w, h);
    gl.disable(gl.DEPTH_TEST);
    const C = this.composite, c = C.uniforms;
    gl.useProgram(C.program);
    this.bindTextures([[c.u_color, t.color], [c.u_depth, t.depth]]);
    gl.uniform2f(c.u_texel, 1 / w, 1 / h);
    gl.uniform1f(c.u_near, o.near);
    gl.uniform1f(c.u_far, o.far);
    gl.uniform1f(c.u_strength, 0.4);
    gl.uniform1f(c.u_radius, 1.4);
    gl.uniform1i(c.u_edl, o.lighting === "edl" ? 1 : 0);
    gl.uniform3f(c.u_bg_top, 0.17, 0.19, 0.23);
    gl.uniform3f(c.u_bg_bottom, 0.07, 0.08, 0.1);
    gl.drawArrays(gl.TRIANGLES, 0, 3);

    if (o.frusta.length) {
      const L = this.lines;
      gl.useProgram(L.program);
      gl.uniformMatrix4fv(L.uniforms.u_view, false, o.view);
      gl.uniformMatrix4fv(L.uniforms.u_proj, false, o.proj);
      gl.bindVertexArray(this.lineVao);
      for (const f of o.frusta) {
        gl.uniform3fv(L.uniforms.u_color, f.color);
        gl.drawArrays(gl.LINES, f.start, f.count);
      }
      gl.bindVertexArray(null);
    }
  }
}

/// WebGL projection for the page's camera (principal point at the centre; camera.h's pixel rule:
/// NDC -1 is the left edge of pixel 0, +1 the top edge of row 0).
function projectionMatrix(fovY, aspect, near, far) {
  const f = 1 / Math.tan(fovY / 2);
  return new Float32Array([f / aspect, 0, 0, 0, 0, f, 0, 0, 0, 0, -(far + near) / (far - near), -1, 0, 0,
    (-2 * far * near) / (far - near), 0]);
}

// ---- the page ------------------------------------------------------------------------------------

const $ = (id) => document.getElementById(id);
const state = {
  scene: null, renderer: null, view: new View(), home: null,
  loadedChunks: 0, allLoaded: false, firstPointsMs: null, allLoadedMs: null, firstChunkMs: null, startMs: performance.now(), pendingCameraMask: -1,
  colorMode: 0, range: [0, 1], scalarIndex: -1,
  dim: false, dimSource: "none", dimVersion: 0,
  live: { inFlight: false, sentVersion: -1, ms: null, wallMs: null, roundTripMs: null, visible: null, requests: 0, errors: 0 },
  viewVersion: 0, selectedCamera: -1, animation: null, frames: 0, frustumRanges: [], redraw: true, error: null,
};

function setStatus(text) { $("status").textContent = text; }
const formatCount = (n) => n.toLocaleString("en-US");

function sceneRadius() {
  const b = state.scene.bounds;
  return Math.max(0.5 * length(sub(b.max, b.min)), 1e-6);
}
function sceneCenter() {
  const b = state.scene.bounds;
  return scale(add(b.min, b.max), 0.5);
}

/// The home view: the bounding sphere framed from in front, a little above and to one side of the
/// up axis (as `pointvis render`'s default view for y-up models).
function homeView() {
  const up = state.scene.up;
  const h1 = Math.abs(up[1]) > 0.9 ? [1, 0, 0] : Math.abs(up[2]) > 0.9 ? [1, 0, 0] : [0, 1, 0];
  const h2 = cross(h1, up);
  const from = normalize(add(add(scale(h1, 0.4), scale(h2, 1.0)), scale(up, 0.3)));
  const v = new View();
  const distance = sceneRadius() / Math.sin(v.fovY / 2) * 1.02;
  v.lookAt(add(sceneCenter(), scale(from, distance)), sceneCenter(), up);
  return v;
}

function copyView(from, to) {
  to.setRows(from.eye, from.right, from.down, from.forward);
  to.distance = from.distance;
  to.fovY = from.fovY;
}

function viewChanged() {
  state.viewVersion++;
  state.redraw = true;
}

function canvasSize() {
  const canvas = $("view");
  const dpr = window.devicePixelRatio || 1;
  let w = Math.max(1, Math.round(canvas.clientWidth * dpr)), h = Math.max(1, Math.round(canvas.clientHeight * dpr));
  const limit = state.scene ? state.scene.max_live_side : 4096;
  const s = Math.min(1, limit / Math.max(w, h));
  return [Math.max(1, Math.floor(w * s)), Math.max(1, Math.floor(h * s))];
}

function nearFar() {
  const r = sceneRadius(), d = length(sub(sceneCenter(), state.view.eye));
  const near = Math.max(r * 1e-4, (d - r) * 0.5);
  return [near, d + r * 1.5];
}

function currentCameraJson() {
  const canvas = $("view");
  return state.view.cameraJson(canvas.width, canvas.height);
}

// ---- frusta ----------------------------------------------------------------------------------------

/// World corners of camera c's image at `depth` (camera z): top-left, top-right, bottom-right, bottom-left.
function frustumCorners(c, depth) {
  const p = parseCameraJson(c, state.scene.up);
  const corner = (u, v) => {
    const x = ((u - c.cx) / c.fx) * depth, y = ((v - c.cy) / c.fy) * depth;
    return add(add(add(p.eye, scale(p.right, x)), scale(p.down, y)), scale(p.forward, depth));
  };
  return { eye: p.eye, up: scale(p.down, -1), corners: [corner(0, 0), corner(c.width, 0), corner(c.width, c.height), corner(0, c.height)] };
}

function frustumSegments(c) {
  const depth = sceneRadius() * 0.25;
  const { eye, up, corners } = frustumCorners(c, depth);
  const segments = [];
  for (let i = 0; i < 4; ++i) segments.push([eye, corners[i]], [corners[i], corners[(i + 1) % 4]]);
  // A small triangle over the top edge marks which way is up in the image.
  const topMid = scale(add(corners[0], corners[1]), 0.5);
  const half = scale(sub(corners[1], corners[0]), 0.2);
  const apex = add(topMid, scale(up, length(half) * 1.2));
  segments.push([sub(topMid, half), apex], [apex, add(topMid, half)]);
  return segments;
}

function buildFrusta() {
  const vertices = [];
  state.frustumRanges = [];
  state.scene.cameras.forEach((cam) => {
    const start = vertices.length / 3;
    for (const [a, b] of frustumSegments(cam.camera)) vertices.push(...a, ...b);
    state.frustumRanges.push({ start, count: vertices.length / 3 - start });
  });
  state.renderer.setLines(vertices);
}

/// Screen position (CSS pixels) of a world point in the current view, or null behind the camera.
function toScreen(p) {
  const v = state.view, canvas = $("view");
  const q = sub(p, v.eye);
  const z = dot(q, v.forward);
  if (z <= 1e-9) return null;
  const f = canvas.clientHeight / 2 / Math.tan(v.fovY / 2);
  return [(dot(q, v.right) / z) * f + canvas.clientWidth / 2, (dot(q, v.down) / z) * f + canvas.clientHeight / 2];
}

function distanceToSegment(p, a, b) {
  const ab = [b[0] - a[0], b[1] - a[1]], ap = [p[0] - a[0], p[1] - a[1]];
  const t = Math.max(0, Math.min(1, (ap[0] * ab[0] + ap[1] * ab[1]) / (ab[0] * ab[0] + ab[1] * ab[1] || 1)));
  return Math.hypot(ap[0] - t * ab[0], ap[1] - t * ab[1]);
}

/// The camera whose frustum lines pass within 8 CSS pixels of (x, y), nearest first; -1 for none.
function pickCamera(x, y) {
  if (!$("show-frusta").checked) return -1;
  let best = -1, bestDistance = 8;
  state.scene.cameras.forEach((cam, k) => {
    for (const [a, b] of frustumSegments(cam.camera)) {
      const sa = toScreen(a), sb = toScreen(b);
      if (!sa || !sb) continue;
      const d = distanceToSegment([x, y], sa, sb);
      if (d < bestDistance) { bestDistance = d; best = k; }
    }
  });
  return best;
}

// ---- masks ------------------------------------------------------------------------------------------

function setDimMask(bits, source) {
  state.renderer.uploadMask(state.renderer.dimMask, bits);
  state.dim = true;
  state.dimSource = source;
  state.dimVersion++;
  state.redraw = true;
}

function clearDim() {
  state.dim = false;
  state.dimSource = "none";
  state.redraw = true;
}

async function requestLiveVisibility() {
  const live = state.live;
  if (STATIC || !$("live").checked || $("hold").checked || live.inFlight) return;
  if (live.sentVersion === state.viewVersion && state.dimSource === "live") return;
  live.inFlight = true;
  const version = state.viewVersion;
  const camera = currentCameraJson();
  const t0 = performance.now();
  try {
    const r = await fetch("/api/visibility", { method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(camera) });
    if (!r.ok) throw new Error(`/api/visibility: ${r.status} ${await r.text()}`);
    const bits = await r.arrayBuffer();
    live.ms = parseFloat(r.headers.get("X-Pointvis-Ms"));
    live.wallMs = parseFloat(r.headers.get("X-Pointvis-Wall-Ms"));
    live.visible = parseInt(r.headers.get("X-Pointvis-Visible"), 10);
    live.sentVersion = version;
    live.requests++;
    if ($("live").checked && !$("hold").checked) {
      setDimMask(bits, "live");
      live.camera = camera;
    }
    live.roundTripMs = performance.now() - t0;
    $("visibility-info").textContent = `${live.ms.toFixed(1)} ms on the server, ${live.roundTripMs.toFixed(1)} ms round trip; ` +
      `${formatCount(live.visible)} of ${formatCount(state.scene.points)} points visible`;
  } catch (e) {
    live.errors++;
    $("visibility-info").textContent = String(e.message || e);
    console.warn(e);
  } finally {
    live.inFlight = false;
    state.redraw = true;
  }
}

async function showCameraMask(k) {
  if (!STATIC && state.scene.stage !== "complete") {
    // The server computes masks once the normals are ready (503 before): ask again then.
    state.pendingCameraMask = k;
    $("visibility-info").textContent = `${state.scene.cameras[k].name}: its mask comes when the cloud is ready`;
    return;
  }
  state.pendingCameraMask = -1;
  const t0 = performance.now();
  const { buffer, headers } = await loadBytes(`cameras/${k}/mask`);
  if (state.selectedCamera !== k) return;
  setDimMask(buffer, "camera " + k);
  const ms = headers.get("X-Pointvis-Ms");
  const visible = headers.get("X-Pointvis-Visible") ?? countBits(buffer, state.scene.points);
  const from = state.scene.cameras[k].mask_from_file ? "from its mask file" : ms ? `computed in ${parseFloat(ms).toFixed(1)} ms` : "computed at export";
  $("visibility-info").textContent = `${state.scene.cameras[k].name}: ${formatCount(+visible)} of ${formatCount(state.scene.points)} points visible (${from}, ${(performance.now() - t0).toFixed(0)} ms to show)`;
}

function countBits(buffer, n) {
  const b = new Uint8Array(buffer);
  let count = 0;
  for (let i = 0; i < n; ++i) count += (b[i >> 3] >> (i & 7)) & 1;
  return count;
}

// ---- flying to a camera -----------------------------------------------------------------------------

function flyTo(target, durationMs) {
  const from = new View();
  copyView(state.view, from);
  const qa = quatFromRows(from.right, from.down, from.forward), qb = quatFromRows(target.right, target.down, target.forward);
  state.animation = { from, target, qa, qb, t0: performance.now(), duration: durationMs };
  state.redraw = true;
}

function stepAnimation(now) {
  const a = state.animation;
  if (!a) return;
  const t = Math.min(1, (now - a.t0) / a.duration), s = t * t * (3 - 2 * t);
  const rows = rowsFromQuat(slerp(a.qa, a.qb, s));
  state.view.setRows(add(a.from.eye, scale(sub(a.target.eye, a.from.eye), s)), rows[0], rows[1], rows[2]);
  state.view.fovY = a.from.fovY + (a.target.fovY - a.from.fovY) * s;
  state.view.distance = a.from.distance + (a.target.distance - a.from.distance) * s;
  if (t >= 1) {
    state.view.setRows(a.target.eye, a.target.right, a.target.down, a.target.forward);
    state.animation = null;
  }
  viewChanged();
}

function viewOfCamera(c) {
  const p = parseCameraJson(c, state.scene.up);
  const v = new View();
  v.setRows(p.eye, p.right, p.down, p.forward);
  v.fovY = p.fovY;
  v.distance = Math.max(dot(sub(sceneCenter(), p.eye), p.forward), sceneRadius() * 0.05);
  return v;
}

function selectCamera(k, animate = true) {
  state.selectedCamera = k;
  $("camera-list").value = String(k);
  if (k < 0) { clearDim(); state.redraw = true; return; }
  $("live").checked = false;
  $("hold").checked = false;
  flyTo(viewOfCamera(state.scene.cameras[k].camera), animate ? 700 : 0);
  showCameraMask(k).catch(reportError);
}

/// Puts the view where a camera JSON says (Load camera, and the tests).
function setCamera(c) {
  const v = viewOfCamera(c);
  state.animation = null;
  copyView(v, state.view);
  viewChanged();
}

// ---- colour modes --------------------------------------------------------------------------------------

function buildColorModes() {
  const s = state.scene, select = $("color-mode"), previous = select.value;
  while (select.options.length) select.remove(0);
  const modes = [];
  if (s.has_colors) modes.push(["rgb", "RGB"]);
  modes.push(["uniform", "Uniform"], ["height", "Height"]);
  s.scalars.forEach((sc, i) => modes.push(["scalar:" + i, sc.name]));
  if (s.has_mask) modes.push(["mask", "Mask (--mask)"]);
  for (const [value, label] of modes) select.add(new Option(label, value));
  select.value = modes.some(([value]) => value === previous) ? previous : s.has_colors ? "rgb" : "uniform";
}

async function applyColorMode() {
  const value = $("color-mode").value, s = state.scene;
  $("legend").hidden = true;
  if (value === "rgb") state.colorMode = 1;
  else if (value === "uniform") state.colorMode = 0;
  else if (value === "height") {
    // up is a signed axis, so the box's extent along it is the range of dot(position, up).
    const a = dot(s.bounds.min, s.up), b = dot(s.bounds.max, s.up);
    state.range = [Math.min(a, b), Math.max(a, b)];
    state.colorMode = 4;
    showLegend(state.range[0], state.range[1], "height");
  } else if (value.startsWith("scalar:")) {
    const i = parseInt(value.slice(7), 10);
    if (state.scalarIndex !== i) {
      const { buffer } = await loadBytes(`scalars/${i}`);
      state.renderer.setScalars(buffer);
      state.scalarIndex = i;
    }
    state.range = [s.scalars[i].min, s.scalars[i].max];
    state.colorMode = 2;
    showLegend(state.range[0], state.range[1], s.scalars[i].name);
  } else if (value === "mask") {
    if (!state.givenMaskLoaded) {
      const { buffer } = await loadBytes("mask");
      state.renderer.uploadMask(state.renderer.givenMask, buffer);
      state.givenMaskLoaded = true;
    }
    state.colorMode = 3;
    showMaskLegend();
  }
  state.redraw = true;
}

const formatValue = (x) => (Math.abs(x) >= 1e4 || (Math.abs(x) < 1e-2 && x !== 0) ? x.toExponential(2) : +x.toFixed(3)).toString();

function showLegend(lo, hi, name) {
  const bar = $("legend-bar"), ctx = bar.getContext("2d"), map = viridis();
  for (let x = 0; x < bar.width; ++x) {
    const i = Math.round((x / (bar.width - 1)) * 255);
    ctx.fillStyle = `rgb(${map[4 * i]},${map[4 * i + 1]},${map[4 * i + 2]})`;
    ctx.fillRect(x, 0, 1, bar.height);
  }
  $("legend-min").textContent = formatValue(lo);
  $("legend-max").textContent = `${formatValue(hi)} (${name})`;
  $("legend").hidden = false;
}

function showMaskLegend() {
  const bar = $("legend-bar"), ctx = bar.getContext("2d");
  const css = (c) => `rgb(${c.map((x) => Math.round(x * 255)).join(",")})`;
  ctx.fillStyle = css(MASK_COLORS.unset);
  ctx.fillRect(0, 0, bar.width / 2, bar.height);
  ctx.fillStyle = css(MASK_COLORS.set);
  ctx.fillRect(bar.width / 2, 0, bar.width / 2, bar.height);
  $("legend-min").textContent = "0";
  $("legend-max").textContent = "1 (mask)";
  $("legend").hidden = false;
}

// ---- drawing ---------------------------------------------------------------------------------------------

function loop(now) {
  requestAnimationFrame(loop);
  frame(now);
}

function frame(now) {
  if (!state.renderer) return;
  stepAnimation(now);
  const canvas = $("view");
  const [w, h] = canvasSize();
  if (canvas.width !== w || canvas.height !== h) {
    canvas.width = w;
    canvas.height = h;
    viewChanged();
  }
  requestLiveVisibility();
  if (!state.redraw) return;
  state.redraw = false;
  const s = state.scene, v = state.view;
  const [near, far] = nearFar();
  const loaded = Math.max(state.renderer.loaded, 1);
  // Splats three point spacings wide cover a scanned surface without holes where its spacing varies
  // (the median spacing is the scale; 2x leaves pinholes on the dragon). While only a
  // subsample is loaded its spacing is sqrt(N / loaded) times larger (points on a surface).
  const spacing = s.point_spacing * Math.sqrt(s.points / loaded);
  const frusta = [];
  if ($("show-frusta").checked)
    state.frustumRanges.forEach((r, k) => frusta.push({ ...r, color: k === state.selectedCamera ? SELECTED_FRUSTUM_COLOR : FRUSTUM_COLOR }));
  state.renderer.draw({
    view: v.glViewMatrix(), proj: projectionMatrix(v.fovY, w / h, near, far), near, far,
    pxPerUnit: h / 2 / Math.tan(v.fovY / 2), sizeWorld: 3 * spacing * parseFloat($("point-size").value),
    colorMode: state.colorMode, range: state.range, up: s.up, lighting: $("lighting").value, dim: state.dim, frusta,
  });
  state.frames++;
  if (state.firstPointsMs === null && state.renderer.loaded > 0) state.firstPointsMs = performance.now() - state.startMs;
}

// ---- input -------------------------------------------------------------------------------------------------

function worldPerPixel() {
  return (state.view.distance * 2 * Math.tan(state.view.fovY / 2)) / $("view").clientHeight;
}

function userMoved() {
  state.animation = null;
  viewChanged();
}

function installControls() {
  const canvas = $("view"), pointers = new Map();
  let gesture = null;
  canvas.addEventListener("contextmenu", (e) => e.preventDefault());
  canvas.addEventListener("pointerdown", (e) => {
    canvas.setPointerCapture(e.pointerId);
    canvas.focus();
    pointers.set(e.pointerId, { x: e.clientX, y: e.clientY });
    gesture = { startX: e.clientX, startY: e.clientY, t0: performance.now(), moved: false, pan: e.button === 2 || e.shiftKey || e.button === 1 };
    canvas.classList.add("dragging");
  });
  canvas.addEventListener("pointermove", (e) => {
    const p = pointers.get(e.pointerId);
    if (!p || !gesture) return;
    const dx = e.clientX - p.x, dy = e.clientY - p.y;
    if (Math.hypot(e.clientX - gesture.startX, e.clientY - gesture.startY) > 4) gesture.moved = true;
    if (pointers.size === 2) {
      const [a, b] = [...pointers.values()];
      const before = Math.hypot(a.x - b.x, a.y - b.y);
      p.x = e.clientX; p.y = e.clientY;
      const after = Math.hypot(a.x - b.x, a.y - b.y);
      if (before > 0 && after > 0) state.view.zoom(before / after, sceneRadius() * 1e-3);
      state.view.pan((dx / 2) * worldPerPixel(), (dy / 2) * worldPerPixel());
      userMoved();
      return;
    }
    p.x = e.clientX; p.y = e.clientY;
    if (gesture.pan) state.view.pan(dx * worldPerPixel(), dy * worldPerPixel());
    else state.view.orbit(-dx * 0.006, -dy * 0.006, state.scene.up);
    userMoved();
  });
  const end = (e) => {
    pointers.delete(e.pointerId);
    canvas.classList.remove("dragging");
    if (gesture && !gesture.moved && performance.now() - gesture.t0 < 600 && pointers.size === 0) {
      const rect = canvas.getBoundingClientRect();
      const k = pickCamera(e.clientX - rect.left, e.clientY - rect.top);
      if (k >= 0) selectCamera(k);
    }
    if (pointers.size === 0) gesture = null;
  };
  canvas.addEventListener("pointerup", end);
  canvas.addEventListener("pointercancel", end);
  canvas.addEventListener("wheel", (e) => {
    e.preventDefault();
    state.view.zoom(Math.exp(Math.max(-100, Math.min(100, e.deltaY)) * 0.002), sceneRadius() * 1e-3);
    userMoved();
  }, { passive: false });
  window.addEventListener("keydown", (e) => {
    if (e.target instanceof HTMLInputElement || e.target instanceof HTMLSelectElement) return;
    const step = 0.08, panStep = 40 * worldPerPixel();
    const keys = {
      ArrowLeft: () => (e.shiftKey ? state.view.pan(-panStep, 0) : state.view.orbit(step, 0, state.scene.up)),
      ArrowRight: () => (e.shiftKey ? state.view.pan(panStep, 0) : state.view.orbit(-step, 0, state.scene.up)),
      ArrowUp: () => (e.shiftKey ? state.view.pan(0, -panStep) : state.view.orbit(0, step, state.scene.up)),
      ArrowDown: () => (e.shiftKey ? state.view.pan(0, panStep) : state.view.orbit(0, -step, state.scene.up)),
      "+": () => state.view.zoom(0.85, sceneRadius() * 1e-3),
      "=": () => state.view.zoom(0.85, sceneRadius() * 1e-3),
      "-": () => state.view.zoom(1 / 0.85, sceneRadius() * 1e-3),
    };
    const k = e.key.length === 1 ? e.key.toLowerCase() : e.key;
    if (keys[e.key]) { keys[e.key](); userMoved(); e.preventDefault(); }
    else if (k === "r") resetView();
    else if (k === "l" && !STATIC && !$("live").disabled) { $("live").checked = !$("live").checked; onLiveToggled(); }
    else if (k === "h" && !STATIC) { $("hold").checked = !$("hold").checked; onLiveToggled(); }
  });
}

function resetView() {
  copyView(state.home, state.view);
  userMoved();
}

function onLiveToggled() {
  if ($("live").checked) {
    state.selectedCamera = -1;
    $("camera-list").value = "-1";
    state.live.sentVersion = -1;
    if (!$("hold").checked) state.dimSource = "pending";
  } else if (!$("hold").checked && state.dimSource === "live") {
    clearDim();
    $("visibility-info").textContent = "";
  }
  state.redraw = true;
}

/// A camera JSON moved between the page's frame (the cloud's positions, which the scene's cameras
/// and the live requests use) and the world's (camera files, `pointvis visible --camera`):
/// world = local + origin. sign +1: local to world; -1: world to local.
function shiftCameraJson(c, origin, sign) {
  const o = (origin || [0, 0, 0]).map((x) => sign * x);
  if (!o.some((x) => x !== 0) || c === null || typeof c !== "object") return c;
  const out = { ...c };
  if (Array.isArray(c.eye) && Array.isArray(c.target)) {
    out.eye = c.eye.map((x, i) => x + o[i]);
    out.target = c.target.map((x, i) => x + o[i]);
    return out;
  }
  const m = c.world_to_camera;
  if (!Array.isArray(m) || m.length !== 16) return c;  // parseCameraJson says what is wrong
  // x_camera = R x + t, and x = x' - o: t' = t - R o.
  const w = m.slice();
  for (let r = 0; r < 3; ++r) w[4 * r + 3] = m[4 * r + 3] - (m[4 * r] * o[0] + m[4 * r + 1] * o[1] + m[4 * r + 2] * o[2]);
  out.world_to_camera = w;
  return out;
}

function saveCamera() {
  const json = JSON.stringify(shiftCameraJson(currentCameraJson(), state.scene.origin, +1), null, 1) + "\n";
  const a = document.createElement("a");
  a.href = URL.createObjectURL(new Blob([json], { type: "application/json" }));
  a.download = "camera.json";
  document.body.appendChild(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 10000);
}

function installPanel() {
  $("color-mode").addEventListener("change", () => applyColorMode().catch(reportError));
  for (const id of ["lighting", "point-size", "show-frusta"]) $(id).addEventListener("input", () => (state.redraw = true));
  $("live").addEventListener("change", onLiveToggled);
  $("hold").addEventListener("change", onLiveToggled);
  $("reset").addEventListener("click", resetView);
  $("save-camera").addEventListener("click", saveCamera);
  $("load-camera").addEventListener("change", async (e) => {
    const file = e.target.files[0];
    if (!file) return;
    try { setCamera(shiftCameraJson(JSON.parse(await file.text()), state.scene.origin, -1)); } catch (err) { reportError(err); }
    e.target.value = "";
  });
  $("camera-list").addEventListener("change", (e) => selectCamera(parseInt(e.target.value, 10)));
  if (STATIC) {
    $("live").disabled = true;
    $("hold").disabled = true;
    $("visibility-info").textContent = "static export: no live visibility (run pointvis view for it)";
  }
}

function reportError(e) {
  state.error = String(e && e.message ? e.message : e);
  setStatus("error: " + state.error);
  console.error(e);
}

// ---- start -----------------------------------------------------------------------------------------------

const sleep = (ms) => new Promise((resolve) => setTimeout(resolve, ms));

/// A later description of the scene (the server publishes it in stages): its first chunks must be
/// those already loaded; what the new stage adds (scalars, masks, normals, live visibility) is
/// offered on the page.
function adoptScene(next) {
  const s = state.scene;
  // The coarse stage may come straight from the file (coarse_viewer_scene_from_file: positions
  // only, in the frame of the file header's origin). When the whole read brings colours, or another
  // origin, what was drawn is loaded again, and the view moves with the frame.
  const shift = sub(s.origin || [0, 0, 0], next.origin || [0, 0, 0]);
  const moved = shift.some((x) => x !== 0);
  if (moved || (next.has_colors && !s.has_colors)) {
    state.renderer.dropChunks();
    state.loadedChunks = 0;
    if (moved) {
      for (const v of [state.view, state.home]) if (v) v.eye = add(v.eye, shift);
      state.scene = next;
      if (next.cameras.length) buildFrusta();
    }
  }
  for (let k = 0; k < state.loadedChunks; ++k)
    if (!next.chunks[k] || next.chunks[k].begin !== s.chunks[k].begin || next.chunks[k].count !== s.chunks[k].count)
      throw new Error(`the server's chunk ${k} changed between stages`);
  const modesChanged = next.scalars.length !== s.scalars.length || next.has_mask !== s.has_mask || next.has_colors !== s.has_colors;
  state.scene = next;
  if (modesChanged) buildColorModes();
  $("lighting").querySelector('option[value="normals"]').disabled = !next.has_normals;
  if (!STATIC) $("live").disabled = !next.live_visibility;
  if (next.stage === "complete" && state.pendingCameraMask >= 0 && state.pendingCameraMask === state.selectedCamera)
    showCameraMask(state.selectedCamera).catch(reportError);
}

async function loadChunk(k) {
  const s = state.scene, { begin, count } = s.chunks[k];
  const [p, c] = await Promise.all([loadBytes(`points/${k}/positions`), s.has_colors ? loadBytes(`points/${k}/colors`) : null]);
  state.renderer.addChunk(k, begin, count, p.buffer, c && c.buffer);
  if (k === 0) state.firstChunkMs = performance.now() - state.startMs;
  state.loadedChunks = k + 1;
  state.redraw = true;
}

/// Chunks as the server publishes them, coarse first, then the normals (which come last when the
/// server estimates them).
async function loadProgressively() {
  const t0 = performance.now();
  let next = null;
  for (;;) {
    const s = state.scene;
    while (state.loadedChunks < s.chunks.length) {
      // The next description is asked for while the chunks load, so a new stage is seen at once.
      if (!next && s.stage !== "complete") next = loadSceneDescription();
      await loadChunk(state.loadedChunks);
      setStatus(`${s.name}: ${formatCount(state.renderer.loaded)} of ${formatCount(s.points)} points` +
        (s.stage === "complete" ? "" : `; the server is ${s.stage === "coarse" ? "ordering the rest" : "estimating normals"}`));
    }
    if (s.stage === "complete") break;
    const described = await (next || loadSceneDescription());
    next = null;
    if (described.stage === "failed") throw new Error("the server could not prepare the cloud: " + described.error);
    if (described.stage === s.stage) { await sleep(100); continue; }
    adoptScene(described);
  }
  const s = state.scene;
  if (s.has_normals)
    for (let k = 0; k < s.chunks.length; ++k) {
      const { buffer } = await loadBytes(`points/${k}/normals`);
      state.renderer.setChunkNormals(k, buffer);
    }
  state.allLoaded = true;
  state.allLoadedMs = performance.now() - state.startMs;
  state.redraw = true;
  setStatus(`${s.name}: ${formatCount(s.points)} points loaded in ${((performance.now() - t0) / 1000).toFixed(1)} s` +
    (STATIC ? "" : ` (the server prepared them in ${(s.ms_prepared / 1000).toFixed(1)} s)`));
}

async function start() {
  try {
    let s = await loadSceneDescription();
    while (s.stage === "reading") {
      setStatus("the server is reading the cloud…");
      await sleep(50);
      s = await loadSceneDescription();
    }
    if (s.stage === "failed") throw new Error("the server could not prepare the cloud: " + s.error);
    state.scene = s;
    document.title = `${s.name} — pointvis view`;
    $("title").textContent = s.name;
    state.renderer = new Renderer($("view"), s.points);
    state.home = homeView();
    copyView(state.home, state.view);
    buildColorModes();
    await applyColorMode();
    if (s.cameras.length) {
      $("camera-section").hidden = false;
      s.cameras.forEach((c, k) => $("camera-list").add(new Option(c.name, String(k))));
      buildFrusta();
    }
    $("lighting").querySelector('option[value="normals"]').disabled = !s.has_normals;
    if (!s.live_visibility && !STATIC) $("live").disabled = true;
    installControls();
    installPanel();
    requestAnimationFrame(loop);
    await loadProgressively();
  } catch (e) {
    reportError(e);
  }
}

// For tests and scripting: the page's camera and state.
window.pointvisViewer = {
  cameraJson: currentCameraJson,
  /// The current camera as "Save camera" writes it (world coordinates).
  savedCameraJson: () => shiftCameraJson(currentCameraJson(), state.scene.origin, +1),
  setCamera,
  selectCamera,
  screenOfWorld: toScreen,
  frustumSegments: (k) => frustumSegments(state.scene.cameras[k].camera),
  /// The canvas's pixels (RGBA, rows top first) as base64, after drawing the current state.
  readPixels: () => {
    frame(performance.now());
    const canvas = $("view"), copy = document.createElement("canvas");
    copy.width = canvas.width;
    copy.height = canvas.height;
    const ctx = copy.getContext("2d");
    ctx.drawImage(canvas, 0, 0);
    const bytes = ctx.getImageData(0, 0, copy.width, copy.height).data;
    let text = "";
    for (let i = 0; i < bytes.length; i += 0x8000) text += String.fromCharCode.apply(null, bytes.subarray(i, i + 0x8000));
    return { width: copy.width, height: copy.height, rgba: btoa(text) };
  },
  state: () => ({
    points: state.scene ? state.scene.points : 0, loaded: state.renderer ? state.renderer.loaded : 0,
    allLoaded: state.allLoaded, firstPointsMs: state.firstPointsMs, firstChunkMs: state.firstChunkMs, allLoadedMs: state.allLoadedMs, frames: state.frames,
    stage: state.scene ? state.scene.stage : "reading", chunks: state.loadedChunks,
    viewVersion: state.viewVersion, dimSource: state.dimSource, dimVersion: state.dimVersion,
    live: { ...state.live }, selectedCamera: state.selectedCamera, animating: !!state.animation,
    redrawPending: state.redraw, error: state.error,
  }),
};
window.pointvisViewer.ready = start();

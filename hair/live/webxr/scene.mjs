// Boxes drawn in each XR view (WebGL 2): what HAIR's answer shows in the headset (hair_client.mjs's
// sceneOf). Translucent, depth-tested, nothing else: the page needs no 3D library.

const VERTEX = `#version 300 es
in vec3 corner;
uniform mat4 projection, view;
uniform vec4 box; // centre xyz, edge length w [m]
void main() { gl_Position = projection * view * vec4(box.xyz + corner * box.w, 1.0); }`;

const FRAGMENT = `#version 300 es
precision mediump float;
uniform vec4 color;
out vec4 outColor;
void main() { outColor = color; }`;

// A unit cube about the origin, as 12 triangles.
const FACES = [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]];
const CUBE = new Float32Array(FACES.flatMap((f) => [f[0], f[1], f[2], f[0], f[2], f[3]].flatMap(
  (c) => [(c & 4 ? 0.5 : -0.5), (c & 2 ? 0.5 : -0.5), (c & 1 ? 0.5 : -0.5)])));

function shader(gl, type, source) {
  const s = gl.createShader(type);
  gl.shaderSource(s, source);
  gl.compileShader(s);
  if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error(gl.getShaderInfoLog(s));
  return s;
}

export class BoxRenderer {
  constructor(gl) {
    this.gl = gl;
    const program = gl.createProgram();
    gl.attachShader(program, shader(gl, gl.VERTEX_SHADER, VERTEX));
    gl.attachShader(program, shader(gl, gl.FRAGMENT_SHADER, FRAGMENT));
    gl.linkProgram(program);
    if (!gl.getProgramParameter(program, gl.LINK_STATUS)) throw new Error(gl.getProgramInfoLog(program));
    this.program = program;
    this.where = Object.fromEntries(["projection", "view", "box", "color"].map((n) => [n, gl.getUniformLocation(program, n)]));
    this.vao = gl.createVertexArray();
    gl.bindVertexArray(this.vao);
    gl.bindBuffer(gl.ARRAY_BUFFER, gl.createBuffer());
    gl.bufferData(gl.ARRAY_BUFFER, CUBE, gl.STATIC_DRAW);
    const at = gl.getAttribLocation(program, "corner");
    gl.enableVertexAttribArray(at);
    gl.vertexAttribPointer(at, 3, gl.FLOAT, false, 0, 0);
  }

  /** Draw `boxes` ({at, size, color}) in one XRView (its projection and the inverse of its pose). */
  draw(view, boxes) {
    const gl = this.gl;
    gl.useProgram(this.program);
    gl.bindVertexArray(this.vao);
    gl.enable(gl.DEPTH_TEST);
    gl.enable(gl.BLEND);
    gl.blendFunc(gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA);
    gl.uniformMatrix4fv(this.where.projection, false, view.projectionMatrix);
    gl.uniformMatrix4fv(this.where.view, false, view.transform.inverse.matrix);
    for (const b of boxes) {
      gl.uniform4f(this.where.box, b.at[0], b.at[1], b.at[2], b.size);
      gl.uniform4fv(this.where.color, b.color);
      gl.drawArrays(gl.TRIANGLES, 0, CUBE.length / 3);
    }
  }
}

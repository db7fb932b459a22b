// Runs hair/live/webxr/index.html's own script under Node with a stand-in browser: a DOM of the page's few
// elements, a WebXR session whose frames pose the viewer and a right hand reaching to GOAL (argv, OpenXR
// local-floor), a WebGL context that draws nothing, and the real WebSocket to `hair live` at URL. Two
// pinches calibrate. Prints one JSON line: the page's status line before and after the session ends, and its calibration text.
import { readFileSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { pathToFileURL } from "node:url";
import { fillPosesAbout, hand } from "./fake_xr.mjs";

const [url, gx, gy, gz] = process.argv.slice(2);
const goal = [Number(gx), Number(gy), Number(gz)];
const here = new URL("../../hair/live/webxr/", import.meta.url);

const elements = {};
const element = (id) => (elements[id] ??= { id, value: "", textContent: "", innerHTML: "", checked: id === "calibrate" });
globalThis.document = { getElementById: element, body: {}, createElement: () => ({ getContext: () => gl }) };
globalThis.location = { search: `?server=${encodeURIComponent(url)}`, hostname: "127.0.0.1" };
const gl = new Proxy({}, { get: (_, name) => (name === "getShaderParameter" || name === "getProgramParameter" ? () => true : () => ({})) });
globalThis.XRWebGLLayer = class { constructor() { this.framebuffer = null; } getViewport() { return { x: 0, y: 0, width: 1, height: 1 }; } };

const listeners = { select: [], end: [] };
let onFrame = null;
const session = {
  inputSources: [{ handedness: "right", hand }],
  renderState: {},
  updateRenderState(state) { this.renderState = state; },
  requestReferenceSpace: async () => ({}),
  requestAnimationFrame(callback) { onFrame = callback; },
  addEventListener(type, fn) { listeners[type].push(fn); },
};
Object.defineProperty(globalThis, "navigator", { value: { xr: { isSessionSupported: async () => true, requestSession: async () => session } }, configurable: true });

const identity = new Float32Array([1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]);
function xrFrame(palm) {
  const transform = { position: { x: 0, y: 1.5, z: 0 }, orientation: { x: 0, y: 0, z: 0, w: 1 }, inverse: { matrix: identity } };
  return {
    getViewerPose: () => ({ transform, views: [{ projectionMatrix: identity, transform }] }),
    fillPoses: fillPosesAbout(palm),
  };
}

const script = readFileSync(new URL("index.html", here), "utf8").match(/<script type="module">([\s\S]*?)<\/script>/)[1]
  .replaceAll('"./', `"${here.href}`);
const file = join(tmpdir(), `hair-page-${process.pid}.mjs`);
writeFileSync(file, script);
await import(pathToFileURL(file).href);
await elements["immersive-ar"].onclick();
for (let k = 0; k < 30 && !onFrame; k++) await new Promise((r) => setTimeout(r, 20));
const rest = [0.2, 0.95, -0.15];
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
for (let k = 0; k < 120; k++) {
  let s = Math.min(k / 60, 1);
  s = s ** 3 * (10 - 15 * s + 6 * s * s);
  const palm = rest.map((r, i) => r + s * (goal[i] + (i === 1 ? 0.05 : 0) - r) + (k >= 105 && i === 0 ? 0.3 : 0));
  onFrame(k * 1000 / 60, xrFrame(palm)); // from frame 105 the hand 0.3 m to the right: the second pinch's point
  if (k === 100 || k === 110) listeners.select.forEach((fn) => fn({ inputSource: { handedness: "right" } })); // two pinches
  await sleep(k < 100 ? 25 : 5);
}
await sleep(100);
const shown = element("status").textContent; // the last answer's line
listeners.end.forEach((fn) => fn()); // the session ends: the page closes its link
await sleep(100);
console.log(JSON.stringify({ shown, ended: element("status").textContent, calibration: element("calibration").innerHTML }));
process.exit(0);

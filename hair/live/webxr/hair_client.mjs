// HAIR's WebXR client: the frames a browser headset sends to `hair live`, and the link that carries them.
//
// No DOM and no WebGL here, so Node runs it too (tests/test_webxr_client.py drives it against a real
// `hair live` server). The frame is hair/schemas/hmd_frame.schema.json in OpenXR's convention, which is
// WebXR's (right-handed, +y up, a view looks along its -z): the viewer's pose, and each tracked hand's 25
// XRHand joints (OpenXR's 26 without the palm; `hair live` maps them to its 21 keypoints).

/** XRHand's joints, in the order `hand.values()` gives them (WebXR Hand Input, section 5). */
export const WEBXR_JOINTS = [
  "wrist",
  "thumb-metacarpal", "thumb-phalanx-proximal", "thumb-phalanx-distal", "thumb-tip",
  ...["index-finger", "middle-finger", "ring-finger", "pinky-finger"].flatMap((f) => [
    `${f}-metacarpal`, `${f}-phalanx-proximal`, `${f}-phalanx-intermediate`, `${f}-phalanx-distal`, `${f}-tip`]),
];

const round = (x) => Math.round(x * 1e5) / 1e5;
const xyz = (p) => [round(p.x), round(p.y), round(p.z)];

/**
 * One hand's 25 joint positions [m] in `space`, or null when the browser cannot pose all of them (the
 * hand is not tracked). `xrFrame.fillPoses` poses them in one call: 16 floats (a column-major matrix)
 * per joint, the translation at 12-14.
 */
export function handJoints(xrFrame, hand, space, buffer = new Float32Array(16 * WEBXR_JOINTS.length)) {
  if (!hand || hand.size !== WEBXR_JOINTS.length) return null;
  const spaces = WEBXR_JOINTS.map((name) => hand.get(name));
  if (!xrFrame.fillPoses(spaces, space, buffer)) return null;
  return spaces.map((_, k) => [round(buffer[16 * k + 12]), round(buffer[16 * k + 13]), round(buffer[16 * k + 14])]);
}

/**
 * The HMD frame for one sample: `t` [s] (never going back), the viewer's pose (an XRViewerPose, or
 * anything with `transform.position` and `transform.orientation`), and by hand (`right`, `left`) its
 * joints from handJoints (null: not tracked).
 */
export function hmdFrame(t, viewerPose, hands = {}) {
  const { position, orientation } = viewerPose.transform;
  const frame = {
    t: round(t),
    frame: "openxr",
    head: { position: xyz(position), orientation: [orientation.x, orientation.y, orientation.z, orientation.w].map(round) },
    hands: {},
  };
  for (const side of ["right", "left"]) {
    const joints = hands[side];
    frame.hands[side] = joints ? { joints } : null;
  }
  return frame;
}

/** The tracked hands of an XR session's input sources, by handedness: {right: XRHand, left: XRHand}. */
export function trackedHands(inputSources) {
  const hands = {};
  for (const source of inputSources) {
    if (source.hand && (source.handedness === "right" || source.handedness === "left")) hands[source.handedness] = source.hand;
  }
  return hands;
}

/**
 * A WebSocket link to `hair live`: one frame in flight at a time (a frame sent while the previous one is
 * unanswered is dropped and counted, so a slow network never queues stale poses), each answer passed to
 * `onAnswer`, an answer with `error` to `onError`. `WebSocketImpl` is the browser's (or Node's) WebSocket.
 */
export class HairLink {
  constructor(url, { onAnswer = () => {}, onError = () => {}, onOpen = () => {}, WebSocketImpl = globalThis.WebSocket } = {}) {
    this.sent = 0;
    this.dropped = 0;
    this.answered = 0;
    this.errors = 0;
    this.roundTripMs = [];
    this.pending = null; // the time the frame in flight was sent [ms]
    this.open = false;
    this.socket = new WebSocketImpl(url);
    this.socket.onopen = () => { this.open = true; onOpen(); };
    this.socket.onclose = () => { this.open = false; };
    this.socket.onerror = () => onError({ error: `cannot reach hair live at ${url}` });
    this.socket.onmessage = (event) => {
      if (this.pending !== null) this.roundTripMs.push(performance.now() - this.pending);
      this.pending = null;
      const answer = JSON.parse(event.data);
      if (answer.error) { this.errors += 1; onError(answer); } else { this.answered += 1; onAnswer(answer); }
    };
  }

  /** Send `frame` unless one is in flight; returns whether it was sent. */
  send(frame) {
    if (!this.open || this.pending !== null) { this.dropped += 1; return false; }
    this.pending = performance.now();
    this.sent += 1;
    this.socket.send(JSON.stringify(frame));
    return true;
  }

  close() { this.socket.close(); }
}

/**
 * What to draw for an answer (served with `--answer-frame headset`, so its positions are in the
 * headset's space): boxes as {at: [x, y, z], size [m], color [r, g, b, a]}. The goals (white; `goals` by
 * id, which a session's first answer carries: keep them), the one the estimate names brighter, the goal
 * hologram (green), the ghost's tool path (blue, fading along the preview), the pointing ray of each hand
 * (yellow, every 10 cm to 2 m); the state, the goal pointed at and the arm's move in `label`.
 */
export function sceneOf(answer, goals = answer.goals || {}) {
  const boxes = Object.entries(goals).map(([id, at]) => ({ at, size: 0.04, color: id === answer.state ? [1, 1, 1, 0.8] : [1, 1, 1, 0.3] }));
  const robot = answer.robot;
  if (robot && robot.hologram) boxes.push({ at: robot.hologram, size: 0.06, color: [0.2, 0.9, 0.3, 0.45] });
  if (robot && robot.ghost) {
    const n = robot.ghost.tool.length;
    robot.ghost.tool.forEach((p, k) => boxes.push({ at: p, size: 0.025, color: [0.3, 0.5, 1.0, 0.7 - 0.5 * k / Math.max(n, 1)] }));
  }
  for (const action of Object.values(answer.actions || {})) {
    if (!action.ray) continue;
    const [o, d] = action.ray;
    for (let s = 0.1; s <= 2.0001; s += 0.1) boxes.push({ at: [o[0] + s * d[0], o[1] + s * d[1], o[2] + s * d[2]], size: 0.012, color: [1.0, 0.85, 0.2, 0.8] });
  }
  const probs = Object.entries(answer.probs || {}).sort((a, b) => b[1] - a[1]);
  const top = probs.length ? `${probs[0][0]} ${probs[0][1].toFixed(2)}` : "";
  const label = `${answer.state}${answer.pointed ? ` · pointing at ${answer.pointed}` : ""}${robot ? ` · arm ${robot.mode}${robot.goal ? ` to ${robot.goal}` : ""}` : ""} (${top})`;
  return { boxes, label };
}

/** The index fingertip's place in WEBXR_JOINTS. */
export const INDEX_TIP = WEBXR_JOINTS.indexOf("index-finger-tip");

/**
 * The calibration `hair live --calibration FILE` takes ({"T_cell_from_headset": 4x4, rows}) from two
 * points touched in the headset's space (WebXR's, y up): `origin`, the cell's origin, and `along`, a point
 * on the cell's +x axis (its height is ignored: the cell's z is the headset's up). For frames in OpenXR's
 * convention, whose points hair.human.headset turns to z up before the calibration applies.
 */
export function calibration(origin, along) {
  const zUp = (p) => [-p[2], -p[0], p[1]]; // OpenXR's axes as the cell's: x forward (-z), y left (-x), z up (y)
  const a = zUp(origin);
  const b = zUp(along);
  const dx = b[0] - a[0];
  const dy = b[1] - a[1];
  const n = Math.hypot(dx, dy);
  if (!(n > 0.05)) throw new Error("the two calibration points must lie at least 5 cm apart across the floor");
  const ex = [dx / n, dy / n, 0];
  const ey = [-ex[1], ex[0], 0]; // z x ex
  const rows = [ex, ey, [0, 0, 1]];
  const t = rows.map((r) => -(r[0] * a[0] + r[1] * a[1] + r[2] * a[2]));
  return { T_cell_from_headset: [...rows.map((r, k) => [...r.map(round), round(t[k])]), [0, 0, 0, 1]] };
}

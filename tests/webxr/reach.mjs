// Drives HAIR's WebXR client module (hair/live/webxr/hair_client.mjs) as a browser would, without a headset:
// an XRFrame-like object poses the viewer and a tracked right hand (25 XRHand joints) reaching from a rest
// point to GOAL (OpenXR local-floor coordinates, given as argv), at 60 Hz, over the real HairLink to a
// `hair live` server at URL. Prints one JSON line: the link's counts and the last answer and its scene.
import { HairLink, handJoints, hmdFrame, sceneOf, trackedHands } from "../../hair/live/webxr/hair_client.mjs";
import { fillPosesAbout, hand } from "./fake_xr.mjs";

const [url, gx, gy, gz] = process.argv.slice(2);
const goal = [Number(gx), Number(gy), Number(gz)];
const head = [0.0, 1.5, 0.0];
const rest = [0.2, 0.95, -0.15];
const source = { handedness: "right", hand };
const frameAt = (palm) => ({ fillPoses: fillPosesAbout(palm) }); // an XRFrame, as far as the hand goes

const answers = [];
let resolveAnswer;
const link = new HairLink(url, {
  onAnswer: (a) => { answers.push(a); resolveAnswer(); },
  onError: (a) => { answers.push(a); resolveAnswer(); },
  onOpen: () => run(),
});

async function run() {
  const d = [goal[0] - head[0], goal[1] - head[1], goal[2] - head[2]];
  const yaw = Math.atan2(-d[0], -d[2]); // about +y; a view looks along -z
  const orientation = { x: 0, y: Math.sin(yaw / 2), z: 0, w: Math.cos(yaw / 2) };
  for (let k = 0; k < 90; k++) {
    let s = Math.min(k / 60, 1);
    s = s ** 3 * (10 - 15 * s + 6 * s * s);
    const palm = rest.map((r, i) => r + s * (goal[i] + (i === 1 ? 0.05 : 0) - r));
    const pose = { transform: { position: { x: head[0], y: head[1], z: head[2] }, orientation } };
    const joints = handJoints(frameAt(palm), trackedHands([source]).right, null);
    const answered = new Promise((r) => { resolveAnswer = r; });
    if (link.send(hmdFrame(k / 60, pose, { right: joints, left: null }))) await answered;
  }
  const last = answers[answers.length - 1];
  const goals = answers[0].goals; // the first answer's: the page keeps them
  console.log(JSON.stringify({ sent: link.sent, answered: link.answered, errors: link.errors, dropped: link.dropped,
                               goals, later: answers.slice(1).some((a) => a.goals), last, scene: sceneOf(last, goals) }));
  link.close();
}

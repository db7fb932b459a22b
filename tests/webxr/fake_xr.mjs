// A stand-in for what a browser's WebXR gives the page: a tracked right hand (an XRHand: joint name ->
// joint space) and the XRFrame's fillPoses that poses its 25 joints about a palm point (each joint's
// matrix column-major, its translation at 12-14; the fingertips spread 3 mm a joint along x).
import { WEBXR_JOINTS } from "../../hair/live/webxr/hair_client.mjs";

export const hand = new Map(WEBXR_JOINTS.map((name) => [name, { joint: name }]));

export function fillPosesAbout(palm) {
  return (spaces, _space, buffer) => {
    spaces.forEach((s, k) => {
      buffer.fill(0, 16 * k, 16 * k + 16);
      [0, 5, 10, 15].forEach((i) => { buffer[16 * k + i] = 1; });
      buffer.set([palm[0] + 0.003 * (WEBXR_JOINTS.indexOf(s.joint) % 5), palm[1], palm[2]], 16 * k + 12);
    });
    return true;
  };
}

// hair_client.mjs's two-point calibration for given points (argv: origin x y z, along x y z), as JSON.
import { calibration } from "../../hair/live/webxr/hair_client.mjs";

const v = process.argv.slice(2).map(Number);
try {
  console.log(JSON.stringify(calibration(v.slice(0, 3), v.slice(3, 6))));
} catch (e) {
  console.log(JSON.stringify({ error: e.message }));
}

// Drawing once per animation frame: stream events and clicks only ask for a draw, and the next
// frame draws everything once, however many asked.

let draw = () => {};
let framePending = false;

//! What a frame draws (main.js sets it once the figures exist).
export function setDraw(fn) { draw = fn; }

//! Asks for a draw on the next animation frame.
export function requestDraw() {
  if (framePending) return;
  framePending = true;
  requestAnimationFrame(() => {
    framePending = false;
    draw();
  });
}

// The camera panel: one line per SSL-Vision camera from the vision receiver's health
// report, red when the camera is flagged; hidden when no camera reports.
"use strict";

function showCameras(cameras) {
  const panel = document.getElementById("cameras");
  panel.hidden = !cameras;
  if (!cameras) return;
  const list = document.getElementById("camera-lines");
  list.replaceChildren(...cameras.map((camera) => {
    const item = document.createElement("li");
    item.textContent = camera.line;
    item.className = camera.problems.length ? "bad" : "ok";
    item.dataset.camera = camera.camera;
    return item;
  }));
}

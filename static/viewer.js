/* The 3D view: this page's own viser frames (the current motion, and the pinned one while comparing),
 * and the motion selected in each. */
import { getJSON, postJSON, TOKEN } from "./api.js";
import { $, fmt } from "./util.js";

export let viewerInfo = null;

/* This page's own 3D views: a frame connects to the viewer under a random key, and the page's
 * selections name that key, so other pages' selections and players never move this one. */
const randomKey = () => Array.from(crypto.getRandomValues(new Uint8Array(18)),
  (b) => "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_"[b % 64]).join("");
export const VIEW_KEY = randomKey();
export const PIN_VIEW_KEY = randomKey();
// Each view: its key, its frame and caption, and the last motion selected in it ({model, condition}).
export const VIEWS = {
  main: { key: VIEW_KEY, frame: "viewer_frame", caption: "viewer_selected", selected: null },
  pinned: { key: PIN_VIEW_KEY, frame: "viewer_frame_pin", caption: "viewer_selected_pin", selected: null },
};

const CAPTIONS = {
  reduced: (c) => `reduced, τ ${fmt(c.torque_scale)}, BoS ${fmt(c.bos_scale)}, ${fmt(c.mass)} kg, ${c.direction}`,
  op3: (c) => `OP3, ${fmt(c.mass)} kg, hip ${fmt(c.hip_height, 4)} m, sl ${fmt(c.step_length, 4)} m, ${c.direction}`,
  lifting: (c, optimum) => `OP3 lift-and-${c.task} with the ${c.constraint} constraint, ${fmt(c.mass)} kg`
    + (optimum === undefined ? "" : `, optimum ${optimum + 1}`),
};

/** Show a stored motion in view `which` ("main" or "pinned"); the caption names what it shows. */
export async function selectMotion(model, chosen, which = "main") {
  const view = VIEWS[which];
  if (!viewerInfo) return;
  // A lifting optimum other than the solution travels as `optimum` in the query, not in the condition.
  const { optimum, ...condition } = chosen;
  view.selected = { model, condition: chosen };
  try {
    const pick = optimum === undefined ? "" : `&optimum=${optimum}`;
    const r = await postJSON(`/api/viewer/select?view=${view.key}${pick}`, { model, condition });
    $(view.caption).textContent = `· ${CAPTIONS[model](r.selected?.condition ?? condition, optimum)}`;
  } catch (err) {
    $(view.caption).textContent = "· that motion is not stored";
  }
}

export async function setupViewer() {
  const info = await getJSON("/api/viewer").catch(() => null);
  viewerInfo = info?.port ? info : null;
}

/** The viser server runs on its own port of the same host the page came from; its websocket URL
 * carries the view key (and the token, which the viewer wants wherever writes do). */
export const viewerUrl = (key = VIEW_KEY) => {
  const ws = `${location.protocol === "https:" ? "wss" : "ws"}://${location.hostname}:${viewerInfo.port}`
    + `/view/${key}${TOKEN ? `?token=${encodeURIComponent(TOKEN)}` : ""}`;
  return `${location.protocol}//${location.hostname}:${viewerInfo.port}/?websocket=${encodeURIComponent(ws)}`;
};

// viser lays its controls out for a phone below 576 px (an open sheet over the scene, which the server
// cannot fold): a narrower frame is drawn this wide and scaled down to fit.
const MIN_FRAME_WIDTH = 600;

/** Keep each 3D view's frame at least MIN_FRAME_WIDTH wide inside its box, scaled to the box. */
export function fitFrames() {
  const fit = (box) => {
    const frame = box.querySelector("iframe");
    if (!box.clientWidth) return; // hidden: fitted once shown
    const scale = Math.min(1, box.clientWidth / MIN_FRAME_WIDTH);
    frame.style.width = `${box.clientWidth / scale}px`;
    frame.style.height = `${box.clientHeight / scale}px`;
    frame.style.transform = scale < 1 ? `scale(${scale})` : "";
  };
  const boxes = new ResizeObserver((entries) => entries.forEach((e) => fit(e.target)));
  for (const box of document.querySelectorAll(".viewer .frame-box")) boxes.observe(box);
}

/* The 3D view: this page's own viser frame, and the motion selected in it. */
import { getJSON, postJSON, TOKEN } from "./api.js";
import { $, fmt } from "./util.js";

export let viewerInfo = null;

export async function selectMotion(model, condition) {
  if (!viewerInfo) return;
  try {
    const r = await postJSON(`/api/viewer/select?view=${VIEW_KEY}`, { model, condition });
    const c = r.selected?.condition ?? condition;
    $("viewer_selected").textContent = {
      reduced: () => `· reduced, τ ${fmt(c.torque_scale)}, BoS ${fmt(c.bos_scale)}, ${fmt(c.mass)} kg, ${c.direction}`,
      op3: () => `· OP3, ${fmt(c.mass)} kg, hip ${fmt(c.hip_height, 4)} m, sl ${fmt(c.step_length, 4)} m, ${c.direction}`,
      lifting: () => `· OP3 lift-and-${c.task} with the ${c.constraint} constraint, ${fmt(c.mass)} kg`,
    }[model]();
  } catch (err) {
    $("viewer_selected").textContent = "· that motion is not stored";
  }
}

export async function setupViewer() {
  const info = await getJSON("/api/viewer").catch(() => null);
  viewerInfo = info?.port ? info : null;
}

/* This page's own 3D view: its frame connects to the viewer under a random key, and the page's
 * selections name that key, so other pages' selections and players never move this one. */
export const VIEW_KEY = Array.from(crypto.getRandomValues(new Uint8Array(18)),
  (b) => "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_"[b % 64]).join("");

/** The viser server runs on its own port of the same host the page came from; its websocket URL
 * carries the view key (and the token, which the viewer wants wherever writes do). */
export const viewerUrl = () => {
  const ws = `${location.protocol === "https:" ? "wss" : "ws"}://${location.hostname}:${viewerInfo.port}`
    + `/view/${VIEW_KEY}${TOKEN ? `?token=${encodeURIComponent(TOKEN)}` : ""}`;
  return `${location.protocol}//${location.hostname}:${viewerInfo.port}/?websocket=${encodeURIComponent(ws)}`;
};

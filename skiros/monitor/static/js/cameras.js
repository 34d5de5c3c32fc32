// The latest RGB and depth image of each camera the task used, with the perception overlays.
import { esc } from "./util.js";

export class Cameras {
  constructor(app, el) { this.app = app; this.el = el; }
  render() {
    const byCamera = new Map();
    for (const img of this.app.store.images.values()) { if (!byCamera.has(img.camera)) byCamera.set(img.camera, {}); byCamera.get(img.camera)[img.channel] = img; }
    if (!byCamera.size) { this.el.innerHTML = `<span class="dim">no camera images yet (they appear when a skill captures)</span>`; return; }
    const tok = encodeURIComponent(this.app.token);
    for (const [camera, ch] of byCamera) {
      let card = this.el.querySelector(`[data-camera="${CSS.escape(camera)}"]`);
      if (!card) {
        if (!this.el.querySelector(".camera")) this.el.innerHTML = "";
        card = document.createElement("div"); card.className = "camera"; card.dataset.camera = camera;
        card.innerHTML = `<div><b>${esc(camera)}</b> <span class="cap dim"></span></div><img data-channel="rgb" alt="rgb"><img data-channel="depth" alt="depth">`;
        this.el.appendChild(card);
      }
      for (const channel of ["rgb", "depth"]) {
        const img = ch[channel]; if (!img) continue; const tag = card.querySelector(`img[data-channel="${channel}"]`);
        if (tag.dataset.version !== String(img.version)) {
          tag.dataset.version = img.version;
          tag.src = `/api/image/${encodeURIComponent(camera)}/${channel}.png?token=${tok}&v=${img.version}`;
        }
      }
      const any = ch.rgb || ch.depth;
      card.querySelector(".cap").textContent = `${any.caption || ""} · t ${Number(any.stamp).toFixed(2)} s`;
    }
  }
}

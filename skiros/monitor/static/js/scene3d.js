// The 3D scene from the world model (never the simulator): one frame per spatial element,
// parented as in the spatial tree with its local pose; boxes from sizes, parts with their meshes,
// camera frustums, measurements, hypotheses' predicted objects and association lines. z is up.
import * as THREE from "../vendor/three.bundle.min.js";

const KIND_COLOR = { part: 0x6fa8dc, gripper: 0xb0b7c3, robot: 0x8e99a8, arm: 0x8e99a8, measurement: 0xff9f43, camera: 0x5aa9ff, element: 0x7b8494 };

export class Scene3D {
  constructor(app, el) {
    this.app = app; this.el = el; this.objects = new Map(); this.meshes = new Map(); this.flashes = new Map();
    this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(window.devicePixelRatio || 1);
    el.appendChild(this.renderer.domElement);
    this.scene = new THREE.Scene(); this.scene.background = new THREE.Color(0x15171c);
    this.camera = new THREE.PerspectiveCamera(50, 1, 0.01, 200); this.camera.up.set(0, 0, 1); this.camera.position.set(2.0, -1.4, 2.2);
    this.controls = new THREE.OrbitControls(this.camera, this.renderer.domElement); this.controls.target.set(0.35, 0.35, 0.35);
    this.scene.add(new THREE.AmbientLight(0xffffff, 0.6));
    const sun = new THREE.DirectionalLight(0xffffff, 1.2); sun.position.set(3, -2, 6); this.scene.add(sun);
    const grid = new THREE.GridHelper(10, 20, 0x3a404c, 0x262b35); grid.rotation.x = Math.PI / 2; this.scene.add(grid);
    this.root = new THREE.Group(); this.scene.add(this.root);
    this.links = new THREE.Group(); this.scene.add(this.links);
    this.raycaster = new THREE.Raycaster();
    this.renderer.domElement.addEventListener("click", (e) => this.pick(e));
    new ResizeObserver(() => this.resize()).observe(el);
    const loop = () => { requestAnimationFrame(loop); this.controls.update(); this.animate(); this.renderer.render(this.scene, this.camera); };
    loop();
  }
  resize() { const w = this.el.clientWidth || 400, h = this.el.clientHeight || 300; this.renderer.setSize(w, h); this.camera.aspect = w / h; this.camera.updateProjectionMatrix(); }
  rebuild() { for (const o of this.objects.values()) o.removeFromParent(); this.objects.clear(); this.update(new Set(this.app.store.elements.keys()), false); }
  frameOf(e) {
    let o = this.objects.get(e.id);
    if (!o) { o = new THREE.Group(); o.userData.id = e.id; this.objects.set(e.id, o); }
    return o;
  }
  update(changed, flash = true) {
    const els = this.app.store.elements;
    for (const id of changed) {
      const e = els.get(id); const o = this.objects.get(id);
      if (!e || !e.pose) { if (o) { o.removeFromParent(); this.objects.delete(id); } continue; }
      const frame = this.frameOf(e);
      frame.position.set(e.pose[0], e.pose[1], e.pose[2]); frame.quaternion.set(e.pose[3], e.pose[4], e.pose[5], e.pose[6]);
      this.dress(frame, e);
      if (flash) this.flashes.set(id, performance.now());
    }
    for (const id of changed) { // parent after every frame exists
      const e = els.get(id); const frame = this.objects.get(id); if (!e || !frame) continue;
      const parent = e.parent && this.objects.get(e.parent);
      (parent || this.root).add(frame);
    }
    this.drawAssociations();
  }
  dress(frame, e) {
    const key = JSON.stringify([e.kind, e.size, e.mesh, e.type, this.frustumOf(e.id)]);
    if (frame.userData.key === key) return; frame.userData.key = key;
    for (const c of [...frame.children]) if (!c.userData.id) frame.remove(c);
    const color = KIND_COLOR[e.kind] ?? KIND_COLOR.element;
    if (e.kind !== "world" && e.kind !== "scene") { const axes = new THREE.AxesHelper(0.08); frame.add(axes); }
    if (e.kind === "camera") { frame.add(this.frustum(this.frustumOf(e.id))); return; }
    if (e.kind === "measurement") { frame.add(new THREE.Mesh(new THREE.SphereGeometry(0.02), new THREE.MeshStandardMaterial({ color }))); return; }
    if (e.mesh) { this.loadMesh(e.mesh).then((geo) => { if (geo) frame.add(this.solid(geo.clone(), color, e)); }); return; }
    if (e.size && e.kind !== "scene" && e.kind !== "world") {
      const geo = new THREE.BoxGeometry(e.size[0], e.size[1], e.size[2]);
      frame.add(this.solid(geo, color, e));
    }
  }
  solid(geo, color, e) {
    const group = new THREE.Group();
    const open = /Compartment|KittingBox|Pallet/.test(e.type || "");
    group.add(new THREE.Mesh(geo, new THREE.MeshStandardMaterial({ color, transparent: true, opacity: open ? 0.25 : 0.85 })));
    group.add(new THREE.LineSegments(new THREE.EdgesGeometry(geo, 30), new THREE.LineBasicMaterial({ color: 0x0b0c10 })));
    group.userData.solid = true;
    return group;
  }
  loadMesh(uri) {
    if (!this.meshes.has(uri)) {
      const url = `/api/mesh?uri=${encodeURIComponent(uri)}&token=${encodeURIComponent(this.app.token)}`;
      this.meshes.set(uri, fetch(url).then((r) => (r.ok ? r.text() : null)).then((text) => {
        if (!text) return null; const obj = new THREE.OBJLoader().parse(text); let geo = null;
        obj.traverse((c) => { if (!geo && c.geometry) geo = c.geometry; }); return geo;
      }).catch(() => null));
    }
    return this.meshes.get(uri);
  }
  frustumOf(camera) { // intrinsics from the camera's latest image, else a 60° Kinect-like view
    const img = this.app.store.images.get(`${camera.split(":").pop()}/rgb`) || this.app.store.images.get(`${camera}/rgb`);
    return img && img.intrinsics ? img.intrinsics : [525, 525, 319.5, 239.5, 640, 480];
  }
  frustum([fx, fy, cx, cy, w, h]) { // the optical frame looks along +z, x right, y down
    const d = 0.25; const c = [[-cx / fx, -cy / fy], [(w - cx) / fx, -cy / fy], [(w - cx) / fx, (h - cy) / fy], [-cx / fx, (h - cy) / fy]].map(([x, y]) => [x * d, y * d, d]);
    const pts = []; for (const p of c) pts.push(0, 0, 0, ...p);
    for (let i = 0; i < 4; i++) pts.push(...c[i], ...c[(i + 1) % 4]);
    const geo = new THREE.BufferGeometry(); geo.setAttribute("position", new THREE.Float32BufferAttribute(pts, 3));
    return new THREE.LineSegments(geo, new THREE.LineBasicMaterial({ color: KIND_COLOR.camera }));
  }
  drawAssociations() { // a line from each measurement to the object a hypothesis associates it with
    for (const c of [...this.links.children]) this.links.remove(c);
    const a = new THREE.Vector3(), b = new THREE.Vector3(); const pts = [];
    this.root.updateMatrixWorld(true);
    for (const h of this.app.store.hypotheses) for (const [, m, o] of h.associations) {
      const om = this.objects.get(m), oo = this.objects.get(o); if (!om || !oo) continue;
      om.getWorldPosition(a); oo.getWorldPosition(b); pts.push(a.x, a.y, a.z, b.x, b.y, b.z);
    }
    if (!pts.length) return;
    const geo = new THREE.BufferGeometry(); geo.setAttribute("position", new THREE.Float32BufferAttribute(pts, 3));
    this.links.add(new THREE.LineSegments(geo, new THREE.LineBasicMaterial({ color: 0xff9f43 })));
  }
  animate() {
    const now = performance.now();
    for (const [id, t0] of this.flashes) {
      const o = this.objects.get(id); const k = Math.max(0, 1 - (now - t0) / 1500);
      if (o) o.traverse((c) => { if (c.material && c.material.emissive && !c.userData.id) c.material.emissive.setRGB(0.35 * k, 0.55 * k, 0.9 * k); });
      if (k === 0) this.flashes.delete(id);
    }
  }
  highlight(id) { this.flashes.set(id, performance.now()); }
  pick(e) {
    const r = this.renderer.domElement.getBoundingClientRect();
    const p = new THREE.Vector2(((e.clientX - r.left) / r.width) * 2 - 1, -((e.clientY - r.top) / r.height) * 2 + 1);
    this.raycaster.setFromCamera(p, this.camera);
    const hit = this.raycaster.intersectObjects(this.root.children, true).find((h) => h.object.isMesh);
    if (!hit) return; let o = hit.object; while (o && !o.userData.id) o = o.parent;
    if (o) { this.app.selectElement(o.userData.id); document.querySelector('.tabs button[data-tab="world"]').click(); }
  }
}

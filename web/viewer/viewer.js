// MobilePoser viewer: draws the true and the predicted body of one item (skeleton, optional mesh,
// ground, root paths, foot contact, device sites) with playback and per-frame error curves. The
// data come from data/*.js scripts written by `mobileposer view` (float32 arrays in base64 behind
// a JSON header); window.mobileposerViewer is the hook for tests and scripting.
(function () {
  'use strict';

  const COLORS = { true: 0x3b7dd8, pred: 0xe8743b, contact: 0x1fa83a, device: 0xd62728 };
  const FOOT_JOINTS = { left: [7, 10], right: [8, 11] };  // ankles and feet (SMPL ids)
  const SIDE_BY_SIDE_M = 1.2;  // distance between the two bodies when shown side by side

  const hook = {
    ready: false,   // true once an item is loaded and its first frame drawn
    frames: 0,      // frames of the current item
    joints: 24,
    frame: 0,       // current frame index
    item: null,     // id of the current item
    items: [],      // ids of every item
    error: null,    // text of a fatal error, if any
    setFrame: (i) => setFrame(i),
    loadItem: (id) => loadItem(id),
    play: () => setPlaying(true),
    pause: () => setPlaying(false),
    // World positions of the drawn joints [[x,y,z] × 24] of 'true' or 'pred', read back from the
    // scene objects (what is on screen, layout offset included).
    drawnJoints: (which) => drawnJoints(which),
  };
  window.mobileposerViewer = hook;

  const $ = (id) => document.getElementById(id);

  function fail(message) {
    hook.error = message;
    const box = $('message');
    box.textContent = message;
    box.style.display = 'block';
  }

  const index = window.mobileposerViewerIndex;
  if (!window.THREE) { fail('three.js did not load (three.js missing next to index.html)'); return; }
  if (!index) { fail('data/index.js did not load (is this the folder `mobileposer view` wrote?)'); return; }
  const THREE = window.THREE;
  hook.items = index.items.map((it) => it.id);
  hook.joints = index.joints;

  // ---- data loading: <script> tags (fetch() of local files is blocked under file://) ----------
  const loaded = {};
  const pending = {};
  window.mobileposerViewerData = function (id, header, base64) {
    const binary = atob(base64);
    const bytes = new Uint8Array(binary.length);
    for (let i = 0; i < binary.length; ++i) bytes[i] = binary.charCodeAt(i);
    const arrays = {};
    for (const [name, a] of Object.entries(header.arrays)) {
      const count = a.shape.reduce((x, y) => x * y, 1);
      arrays[name] = new Float32Array(bytes.buffer, a.offset, count);
    }
    loaded[id] = { header, arrays };
    (pending[id] || []).forEach((p) => p.resolve(loaded[id]));
    delete pending[id];
  };
  function loadData(id, file) {
    if (loaded[id]) return Promise.resolve(loaded[id]);
    return new Promise((resolve, reject) => {
      const first = !pending[id];
      (pending[id] = pending[id] || []).push({ resolve, reject });
      if (!first) return;
      const script = document.createElement('script');
      script.src = file;
      script.onerror = () => {
        (pending[id] || []).forEach((p) => p.reject(new Error('cannot load ' + file)));
        delete pending[id];
      };
      document.head.appendChild(script);
    });
  }

  // ---- scene ---------------------------------------------------------------------------------
  const canvas = $('scene');
  let renderer;
  try {
    renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
  } catch (e) {
    fail('WebGL is not available: ' + e.message);
    return;
  }
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xe9edf1);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x8899aa, 2.2));
  const sun = new THREE.DirectionalLight(0xffffff, 1.6);
  sun.position.set(3, 6, 4);
  scene.add(sun);
  const camera = new THREE.PerspectiveCamera(45, 1, 0.05, 200);

  const ground = new THREE.Group();
  const groundPlane = new THREE.Mesh(new THREE.PlaneGeometry(40, 40),
    new THREE.MeshLambertMaterial({ color: 0xd5dbe1 }));
  groundPlane.rotation.x = -Math.PI / 2;
  ground.add(groundPlane);
  const grid = new THREE.GridHelper(40, 80, 0x8d99a6, 0xb3bcc6);
  grid.position.y = 0.002;
  ground.add(grid);
  scene.add(ground);

  const unitY = new THREE.Vector3(0, 1, 0);
  const tmp = { m: new THREE.Matrix4(), q: new THREE.Quaternion(), s: new THREE.Vector3(),
                a: new THREE.Vector3(), b: new THREE.Vector3(), d: new THREE.Vector3() };

  // One drawn body: joints, bones, device sites, root path, optional mesh; `which` = true|pred.
  class Body {
    constructor(which) {
      this.which = which;
      this.group = new THREE.Group();
      const color = new THREE.Color(COLORS[which]);
      this.jointMesh = new THREE.InstancedMesh(new THREE.SphereGeometry(0.035, 12, 8),
        new THREE.MeshLambertMaterial({ color: 0xffffff }), index.joints);
      for (let j = 0; j < index.joints; ++j) this.jointMesh.setColorAt(j, color);
      this.boneMesh = new THREE.InstancedMesh(new THREE.CylinderGeometry(0.018, 0.018, 1, 8),
        new THREE.MeshLambertMaterial({ color: COLORS[which] }), index.joints - 1);
      this.deviceMesh = new THREE.InstancedMesh(new THREE.BoxGeometry(0.07, 0.05, 0.025),
        new THREE.MeshLambertMaterial({ color: COLORS.device }), index.slot_names.length);
      for (const m of [this.jointMesh, this.boneMesh, this.deviceMesh]) {
        m.frustumCulled = false;
        this.group.add(m);
      }
      this.skeleton = new THREE.Group();
      this.skeleton.add(this.jointMesh, this.boneMesh);
      this.group.add(this.skeleton);
      this.path = new THREE.Line(new THREE.BufferGeometry(),
        new THREE.LineBasicMaterial({ color: COLORS[which] }));
      this.path.frustumCulled = false;
      this.group.add(this.path);
      this.mesh = null;
      this.color = color;
      scene.add(this.group);
    }

    setItem(item, mesh) {
      const a = item.arrays;
      this.joints = a['joints_' + this.which];
      this.sensors = a['sensors_' + this.which];
      this.contact = a['contact_' + this.which] || null;
      this.rotations = a['rotations_' + this.which] || null;
      this.slots = item.header.slots || [];
      const frames = item.header.frames, J = index.joints;
      const path = new Float32Array(frames * 3);
      for (let t = 0; t < frames; ++t) {
        path[3 * t] = this.joints[t * J * 3];
        path[3 * t + 1] = item.header.floor_y + 0.01;
        path[3 * t + 2] = this.joints[t * J * 3 + 2];
      }
      this.path.geometry.dispose();
      this.path.geometry = new THREE.BufferGeometry();
      this.path.geometry.setAttribute('position', new THREE.BufferAttribute(path, 3));
      if (this.mesh) { this.group.remove(this.mesh); this.mesh.geometry.dispose(); this.mesh = null; }
      if (mesh && this.rotations) {
        const g = new THREE.BufferGeometry();
        const V = mesh.header.vertices;
        g.setAttribute('position', new THREE.BufferAttribute(new Float32Array(V * 3), 3));
        g.setIndex(new THREE.BufferAttribute(Uint32Array.from(mesh.arrays.faces), 1));
        this.mesh = new THREE.Mesh(g, new THREE.MeshLambertMaterial({
          color: COLORS[this.which], transparent: true, opacity: 0.55, side: THREE.DoubleSide,
          depthWrite: false }));
        this.mesh.frustumCulled = false;
        this.meshData = mesh.arrays;
        this.group.add(this.mesh);
      }
    }

    // Pose of frame t: joint spheres, bones between joint and parent, contact colours, devices.
    draw(t, parents) {
      const J = index.joints, p = this.joints, base = t * J * 3;
      const m = tmp.m, q = tmp.q, s = tmp.s, a = tmp.a, b = tmp.b, d = tmp.d;
      const inContact = (side) => {
        if (!this.contact) return false;
        return this.contact[t * 2 + (side === 'left' ? 0 : 1)] > 0.5;
      };
      for (let j = 0; j < J; ++j) {
        a.set(p[base + 3 * j], p[base + 3 * j + 1], p[base + 3 * j + 2]);
        m.makeTranslation(a.x, a.y, a.z);
        this.jointMesh.setMatrixAt(j, m);
        this.jointMesh.setColorAt(j, this.color);
      }
      for (const side of ['left', 'right']) {
        if (!inContact(side)) continue;
        const green = new THREE.Color(COLORS.contact);
        for (const j of FOOT_JOINTS[side]) {
          this.jointMesh.setColorAt(j, green);
          this.jointMesh.getMatrixAt(j, m);
          m.scale(s.set(1.5, 1.5, 1.5));
          this.jointMesh.setMatrixAt(j, m);
        }
      }
      let bone = 0;
      for (let j = 1; j < J; ++j) {
        const k = parents[j];
        a.set(p[base + 3 * j], p[base + 3 * j + 1], p[base + 3 * j + 2]);
        b.set(p[base + 3 * k], p[base + 3 * k + 1], p[base + 3 * k + 2]);
        d.subVectors(a, b);
        const length = d.length();
        q.setFromUnitVectors(unitY, length > 1e-9 ? d.clone().divideScalar(length) : unitY);
        m.compose(a.add(b).multiplyScalar(0.5), q, s.set(1, Math.max(length, 1e-6), 1));
        this.boneMesh.setMatrixAt(bone++, m);
      }
      const S = index.slot_names.length;
      for (let k = 0; k < S; ++k) {
        const shown = this.slots.indexOf(k) >= 0;
        const o = (t * S + k) * 3;
        m.compose(a.set(this.sensors[o], this.sensors[o + 1], this.sensors[o + 2]),
          q.identity(), s.setScalar(shown ? 1 : 0));
        this.deviceMesh.setMatrixAt(k, m);
      }
      this.jointMesh.instanceMatrix.needsUpdate = true;
      this.jointMesh.instanceColor.needsUpdate = true;
      this.boneMesh.instanceMatrix.needsUpdate = true;
      this.deviceMesh.instanceMatrix.needsUpdate = true;
      if (this.mesh && this.mesh.visible) this.skin(t);
    }

    // Linear blend skinning as the C++ side does it (body/lbs.h):
    // v = Σ_k w_k (R_k (v_rest − j_rest_k) + p_k), with the four largest weights per vertex.
    skin(t) {
      const md = this.meshData, J = index.joints;
      const R = this.rotations, p = this.joints, rj = md.rest_joints;
      const offset = new Float32Array(J * 3);  // p_k − R_k j_rest_k
      for (let k = 0; k < J; ++k) {
        const r = (t * J + k) * 9, o = (t * J + k) * 3;
        for (let i = 0; i < 3; ++i) {
          offset[3 * k + i] = p[o + i] - (R[r + 3 * i] * rj[3 * k] + R[r + 3 * i + 1] * rj[3 * k + 1] +
                                          R[r + 3 * i + 2] * rj[3 * k + 2]);
        }
      }
      const pos = this.mesh.geometry.attributes.position.array;
      const v = md.rest_vertices, idx = md.skin_index, w = md.skin_weight;
      const V = pos.length / 3;
      for (let n = 0; n < V; ++n) {
        let x = 0, y = 0, z = 0;
        const vx = v[3 * n], vy = v[3 * n + 1], vz = v[3 * n + 2];
        for (let c = 0; c < 4; ++c) {
          const wk = w[4 * n + c];
          if (wk === 0) continue;
          const k = idx[4 * n + c], r = (t * J + k) * 9;
          x += wk * (R[r] * vx + R[r + 1] * vy + R[r + 2] * vz + offset[3 * k]);
          y += wk * (R[r + 3] * vx + R[r + 4] * vy + R[r + 5] * vz + offset[3 * k + 1]);
          z += wk * (R[r + 6] * vx + R[r + 7] * vy + R[r + 8] * vz + offset[3 * k + 2]);
        }
        pos[3 * n] = x; pos[3 * n + 1] = y; pos[3 * n + 2] = z;
      }
      this.mesh.geometry.attributes.position.needsUpdate = true;
      this.mesh.geometry.computeVertexNormals();
    }
  }

  const bodies = { true: new Body('true'), pred: new Body('pred') };

  // ---- state ---------------------------------------------------------------------------------
  const state = {
    item: null,         // {header, arrays} of the current item
    meta: null,         // its entry in index.items
    frame: 0,
    playing: false,
    speed: 1,
    clock: 0,           // fractional frame position while playing
    lateral: new THREE.Vector3(1, 0, 0),  // side-by-side offset direction
    camera: { azimuth: 0, elevation: 0.28, distance: 4.2, extra: 0, target: new THREE.Vector3() },
  };

  function drawnJoints(which) {
    const body = bodies[which === 'pred' ? 'pred' : 'true'];
    const out = [];
    body.group.updateMatrixWorld(true);
    for (let j = 0; j < index.joints; ++j) {
      body.jointMesh.getMatrixAt(j, tmp.m);
      tmp.a.setFromMatrixPosition(tmp.m).applyMatrix4(body.group.matrixWorld);
      out.push([tmp.a.x, tmp.a.y, tmp.a.z]);
    }
    return out;
  }

  function applyLayout() {
    const side = $('layout').value === 'side';
    const half = side ? SIDE_BY_SIDE_M / 2 : 0;
    bodies.true.group.position.copy(state.lateral).multiplyScalar(-half);
    bodies.pred.group.position.copy(state.lateral).multiplyScalar(half);
  }

  function applyVisibility() {
    const skeleton = $('show-skeleton').checked, mesh = $('show-mesh').checked;
    for (const b of Object.values(bodies)) {
      b.skeleton.visible = skeleton;
      b.path.visible = $('show-trajectory').checked;
      b.deviceMesh.visible = $('show-devices').checked;
      if (b.mesh) b.mesh.visible = mesh;
    }
  }

  function resize() {
    const w = canvas.clientWidth || 640, h = canvas.clientHeight || 480;
    if (canvas.width !== Math.floor(w * renderer.getPixelRatio()) ||
        canvas.height !== Math.floor(h * renderer.getPixelRatio())) {
      renderer.setSize(w, h, false);
    }
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
  }

  function updateCamera() {
    const c = state.camera;
    if ($('follow').checked && state.item) {
      // Midway between the two roots, backing off as the predicted path drifts from the true
      // one, so both bodies stay in view.
      const J = index.joints, t = state.frame, jt = bodies.true.joints, jp = bodies.pred.joints;
      tmp.a.set(jt[t * J * 3], jt[t * J * 3 + 1], jt[t * J * 3 + 2]).add(bodies.true.group.position);
      tmp.b.set(jp[t * J * 3], jp[t * J * 3 + 1], jp[t * J * 3 + 2]).add(bodies.pred.group.position);
      c.target.addVectors(tmp.a, tmp.b).multiplyScalar(0.5);
      c.extra = Math.max(0, tmp.a.distanceTo(tmp.b) - SIDE_BY_SIDE_M) * 1.2;
    } else {
      c.extra = c.extra || 0;
    }
    const ce = Math.cos(c.elevation), r = c.distance + c.extra;
    camera.position.set(c.target.x + r * ce * Math.sin(c.azimuth),
      c.target.y + r * Math.sin(c.elevation),
      c.target.z + r * ce * Math.cos(c.azimuth));
    camera.lookAt(c.target);
  }

  function render() {
    resize();
    updateCamera();
    renderer.render(scene, camera);
  }

  // ---- error curves --------------------------------------------------------------------------
  const plot = $('errors');
  function drawErrors() {
    const ctx = plot.getContext('2d');
    const W = plot.width, H = plot.height;
    ctx.clearRect(0, 0, W, H);
    if (!state.item) return;
    const curves = [
      ['joint_error_cm', 'joint position error (cm)', '#7b3fa0'],
      ['translation_error_cm', 'translation error since frame 0 (cm)', '#1f7a8c'],
    ];
    const frames = state.item.header.frames;
    const left = 40, right = W - 8, panel = (H - 10) / curves.length;
    curves.forEach(([key, label, color], c) => {
      const y = state.item.arrays[key];
      const top = 6 + c * panel + 14, bottom = 6 + (c + 1) * panel - 14;
      let max = 0;
      for (let t = 0; t < frames; ++t) if (isFinite(y[t])) max = Math.max(max, y[t]);
      max = max > 0 ? max * 1.1 : 1;
      ctx.fillStyle = '#333';
      ctx.font = '11px system-ui, sans-serif';
      ctx.fillText(label + ': ' + (isFinite(y[state.frame]) ? y[state.frame].toFixed(2) : 'n/a'),
        left, top - 4);
      ctx.fillStyle = '#666';
      ctx.fillText(max.toFixed(1), 2, top + 8);
      ctx.fillText('0', 2, bottom);
      ctx.strokeStyle = '#ccc';
      ctx.strokeRect(left, top, right - left, bottom - top);
      ctx.strokeStyle = color;
      ctx.lineWidth = 1.5;
      ctx.beginPath();
      for (let t = 0; t < frames; ++t) {
        const x = left + (right - left) * (frames > 1 ? t / (frames - 1) : 0);
        const v = top + (bottom - top) * (1 - (isFinite(y[t]) ? y[t] : 0) / max);
        if (t === 0) ctx.moveTo(x, v); else ctx.lineTo(x, v);
      }
      ctx.stroke();
    });
    // The cursor: the frame on screen.
    const x = left + (right - left) * (frames > 1 ? state.frame / (frames - 1) : 0);
    ctx.strokeStyle = '#d62728';
    ctx.lineWidth = 1;
    ctx.beginPath();
    ctx.moveTo(x, 4);
    ctx.lineTo(x, H - 4);
    ctx.stroke();
    hook.cursorX = x;
  }
  function seekFromPlot(event) {
    if (!state.item) return;
    const rect = plot.getBoundingClientRect();
    const x = (event.clientX - rect.left) * plot.width / rect.width;
    const frames = state.item.header.frames;
    setFrame(Math.round((x - 40) / (plot.width - 48) * (frames - 1)));
  }
  plot.addEventListener('mousedown', (e) => { seekFromPlot(e); });
  plot.addEventListener('mousemove', (e) => { if (e.buttons & 1) seekFromPlot(e); });

  // ---- frame / playback ----------------------------------------------------------------------
  function setFrame(i) {
    if (!state.item) return hook.frame;
    const frames = state.item.header.frames;
    const t = Math.max(0, Math.min(frames - 1, Math.round(Number(i) || 0)));
    state.frame = t;
    hook.frame = t;
    if (!state.playing) state.clock = t;
    bodies.true.draw(t, index.parents);
    bodies.pred.draw(t, index.parents);
    const slider = $('slider');
    if (Number(slider.value) !== t) slider.value = String(t);
    const fps = state.item.header.fps;
    $('time').textContent = 'frame ' + t + ' / ' + (frames - 1) + '  (' + (t / fps).toFixed(2) +
      ' s of ' + ((frames - 1) / fps).toFixed(2) + ' s, ' + fps + ' Hz)';
    drawContact(t);
    drawErrors();
    render();
    return t;
  }

  function drawContact(t) {
    const box = $('contact');
    box.textContent = 'foot contact: ';
    for (const which of ['true', 'pred']) {
      const c = state.item.arrays['contact_' + which];
      const part = document.createElement('span');
      part.textContent = (which === 'true' ? 'truth ' : ' prediction ');
      box.appendChild(part);
      for (const [k, name] of [[0, 'L'], [1, 'R']]) {
        const s = document.createElement('span');
        if (!c) { s.textContent = name + ' n/a '; s.className = 'off'; }
        else {
          const v = c[t * 2 + k];
          s.className = v > 0.5 ? 'on' : 'off';
          s.textContent = name + (which === 'pred' ? ' ' + v.toFixed(2) : (v > 0.5 ? ' on' : ' off')) + ' ';
        }
        box.appendChild(s);
      }
    }
  }

  function setPlaying(on) {
    state.playing = !!on && !!state.item;
    state.clock = state.frame;
    $('play').textContent = state.playing ? 'Pause' : 'Play';
    last = null;
  }

  let last = null;
  function tick(now) {
    if (state.playing && state.item) {
      if (last !== null) {
        const frames = state.item.header.frames;
        state.clock += (now - last) / 1000 * state.item.header.fps * state.speed;
        if (state.clock > frames - 1) state.clock = 0;  // loop
        const t = Math.floor(state.clock);
        if (t !== state.frame) setFrame(t);
      }
      last = now;
    }
    requestAnimationFrame(tick);
  }

  // ---- items ---------------------------------------------------------------------------------
  let meshData = null;
  async function loadItem(id, frame) {
    const meta = index.items.find((it) => it.id === id) || index.items[0];
    if (!meta) { fail('no item in data/index.js'); return; }
    try {
      if (index.mesh && !meshData) meshData = await loadData('mesh', index.mesh);
      const item = await loadData(meta.id, meta.file);
      setPlaying(false);
      state.item = item;
      state.meta = meta;
      hook.item = meta.id;
      hook.frames = item.header.frames;
      $('item').value = meta.id;
      const slider = $('slider');
      slider.max = String(item.header.frames - 1);
      bodies.true.setItem(item, meshData);
      bodies.pred.setItem(item, meshData);
      ground.position.y = item.header.floor_y;
      // Side by side: across the overall direction of travel, so the two paths stay apart.
      const J = index.joints, jt = item.arrays.joints_true, T = item.header.frames;
      const dx = jt[(T - 1) * J * 3] - jt[0], dz = jt[(T - 1) * J * 3 + 2] - jt[2];
      const travel = Math.hypot(dx, dz);
      state.lateral.set(travel > 0.5 ? -dz / travel : 1, 0, travel > 0.5 ? dx / travel : 0);
      state.camera.azimuth = Math.atan2(-state.lateral.z, state.lateral.x);
      applyLayout();
      applyVisibility();
      const metrics = Object.entries(item.header.metrics || {})
        .map(([k, v]) => k + ' ' + (v === null ? 'n/a' : v.toFixed(2))).join(', ');
      $('metrics').textContent = (item.header.sequence_name || '') + ' #' + item.header.sequence +
        (metrics ? ' — ' + metrics : '');
      const names = (item.header.slots || []).map((k) => index.slot_names[k]);
      $('devices').textContent = 'devices (red boxes): ' +
        (names.length ? names.join(', ') + ' (combo ' + item.header.combo + ')' : 'combo unknown');
      setFrame(frame === undefined ? 0 : frame);
      hook.ready = true;
      document.body.dataset.ready = '1';
    } catch (e) {
      fail(String(e && e.message || e));
    }
  }

  function parseHash() {
    const out = {};
    for (const part of location.hash.replace(/^#/, '').split('&')) {
      const [k, v] = part.split('=');
      if (k) out[decodeURIComponent(k)] = decodeURIComponent(v || '');
    }
    return out;
  }

  // ---- controls ------------------------------------------------------------------------------
  $('title').textContent = index.title;
  document.title = 'MobilePoser viewer: ' + index.title;
  for (const it of index.items) {
    const option = document.createElement('option');
    option.value = it.id;
    option.textContent = it.label + ' — ' + it.frames + ' frames';
    $('item').appendChild(option);
  }
  $('item').addEventListener('change', (e) => loadItem(e.target.value));
  $('slider').addEventListener('input', (e) => { setPlaying(false); setFrame(e.target.value); });
  $('play').addEventListener('click', () => setPlaying(!state.playing));
  $('step-back').addEventListener('click', () => { setPlaying(false); setFrame(state.frame - 1); });
  $('step-forward').addEventListener('click', () => { setPlaying(false); setFrame(state.frame + 1); });
  $('speed').addEventListener('change', (e) => { state.speed = Number(e.target.value); });
  $('layout').addEventListener('change', () => { applyLayout(); setFrame(state.frame); });
  for (const id of ['show-skeleton', 'show-mesh', 'show-trajectory', 'show-devices', 'follow']) {
    $(id).addEventListener('change', () => { applyVisibility(); setFrame(state.frame); });
  }
  if (!index.mesh) $('show-mesh').parentElement.style.display = 'none';
  document.addEventListener('keydown', (e) => {
    if (e.target && e.target.tagName === 'SELECT') return;
    if (e.key === ' ') { setPlaying(!state.playing); e.preventDefault(); }
    if (e.key === 'ArrowLeft') { setPlaying(false); setFrame(state.frame - 1); }
    if (e.key === 'ArrowRight') { setPlaying(false); setFrame(state.frame + 1); }
  });
  // Orbit: drag rotates about the target, the wheel zooms.
  let drag = null;
  canvas.addEventListener('mousedown', (e) => { drag = { x: e.clientX, y: e.clientY }; });
  window.addEventListener('mouseup', () => { drag = null; });
  window.addEventListener('mousemove', (e) => {
    if (!drag) return;
    state.camera.azimuth -= (e.clientX - drag.x) * 0.008;
    state.camera.elevation = Math.max(-0.2, Math.min(1.5,
      state.camera.elevation + (e.clientY - drag.y) * 0.006));
    drag = { x: e.clientX, y: e.clientY };
    render();
  });
  canvas.addEventListener('wheel', (e) => {
    state.camera.distance = Math.max(0.8, Math.min(40, state.camera.distance * Math.exp(e.deltaY * 0.001)));
    e.preventDefault();
    render();
  }, { passive: false });
  window.addEventListener('resize', () => render());
  window.addEventListener('hashchange', () => {
    const h = parseHash();
    if (h.item && h.item !== hook.item) loadItem(h.item, h.frame !== undefined ? Number(h.frame) : 0);
    else if (h.frame !== undefined) setFrame(Number(h.frame));
  });

  const h = parseHash();
  if (h.layout === 'overlay') $('layout').value = 'overlay';
  loadItem(h.item || index.items[0].id, h.frame !== undefined ? Number(h.frame) : 0);
  requestAnimationFrame(tick);
})();

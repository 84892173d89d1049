// The rvdock viewer: an interactive replay of one run (crates/rvdock-plot/src/viewer).
//
// The scene is the target's LVLH frame in metres (x radial, drawn up; y along-track; z orbit
// normal). Bodies are moved to the samples of the embedded data: positions interpolated
// linearly, attitudes by slerp, between the two samples around the current time.
// `window.rvdockViewer` exposes the state for tests (see the Rust module docs).
(function () {
  'use strict';

  const FORMAT = 'rvdock-viewer/1';
  const SERVICER_COLORS = ['#1f77b4', '#ff7f0e', '#2ca02c', '#d62728', '#9467bd', '#8c564b',
    '#e377c2', '#7f7f7f', '#bcbd22', '#17becf'];
  const PAIR_COLORS = ['#d0d4da', '#c47a45', '#8f8ad0', '#27b07f', '#e7298a', '#8bc34a'];
  const EVENT_COLORS = { closest_approach: '#f0ad4e', docked: '#5cb85c', fault: '#e5534b' };
  const OBSTACLE_COLOR = '#d9534f';

  const $ = (id) => document.getElementById(id);
  const servicerColor = (id) => SERVICER_COLORS[(Math.max(id, 1) - 1) % SERVICER_COLORS.length];
  const num = (v) => (v === null || v === undefined ? NaN : v);

  function fatal(message) {
    const box = document.createElement('div');
    box.id = 'fatal';
    box.textContent = message;
    document.body.appendChild(box);
  }

  const vendor = window.RVDOCK_THREE;
  if (!vendor) {
    fatal('three.js did not load: the page is incomplete.');
    return;
  }
  const { THREE, OrbitControls } = vendor;
  const D = JSON.parse($('rvdock-data').textContent);
  if (D.format !== FORMAT) {
    fatal('This page holds data of format "' + D.format + '"; this viewer reads ' + FORMAT + '.');
    return;
  }

  const T = D.t_s;
  const N = T.length;
  const T0 = T[0];
  const T1 = T[N - 1];
  const SERVICERS = D.servicers;

  // ---- time ------------------------------------------------------------------------------

  /** The sample k with T[k] <= t < T[k+1] and the fraction a of the way to k+1. */
  function frameAt(t) {
    if (!(t > T0)) return { k: 0, a: 0 };
    if (t >= T1) return { k: N - 1, a: 0 };
    let lo = 0;
    let hi = N - 1;
    while (hi - lo > 1) {
      const mid = (lo + hi) >> 1;
      if (T[mid] <= t) lo = mid; else hi = mid;
    }
    return { k: lo, a: (t - T[lo]) / (T[hi] - T[lo]) };
  }
  const lerp = (v, f) => (f.a === 0 ? num(v[f.k]) : num(v[f.k]) + (num(v[f.k + 1]) - num(v[f.k])) * f.a);
  function lerp3(v, f, out) {
    const p = v[f.k];
    if (f.a === 0) return out.set(num(p[0]), num(p[1]), num(p[2]));
    const q = v[f.k + 1];
    return out.set(num(p[0]) + (num(q[0]) - num(p[0])) * f.a, num(p[1]) + (num(q[1]) - num(p[1])) * f.a,
      num(p[2]) + (num(q[2]) - num(p[2])) * f.a);
  }
  const qa = new THREE.Quaternion();
  const qb = new THREE.Quaternion();
  /** Attitude [w, x, y, z] samples at frame f, into out (three's order is x, y, z, w). */
  function slerp4(v, f, out) {
    const p = v[f.k];
    qa.set(num(p[1]), num(p[2]), num(p[3]), num(p[0]));
    if (f.a === 0) return out.copy(qa);
    const q = v[f.k + 1];
    qb.set(num(q[1]), num(q[2]), num(q[3]), num(q[0]));
    return out.slerpQuaternions(qa, qb, f.a);
  }

  // ---- renderer, camera ------------------------------------------------------------------

  const canvas = $('scene');
  let renderer;
  try {
    renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
  } catch (e) {
    fatal('WebGL is not available in this browser, so the 3D view cannot be drawn (' + e.message + ').');
    return;
  }
  renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0x0e1117);
  const camera = new THREE.PerspectiveCamera(45, 1, 0.02, 20000);
  camera.up.set(1, 0, 0); // radial up
  const controls = new OrbitControls(camera, canvas);
  controls.enableDamping = false;
  controls.screenSpacePanning = true;
  scene.add(new THREE.AmbientLight(0xffffff, 1.1));
  const sun = new THREE.DirectionalLight(0xffffff, 2.2);
  sun.position.set(20, -12, 16);
  scene.add(sun);
  const fill = new THREE.DirectionalLight(0xffffff, 0.6);
  fill.position.set(-10, 14, -8);
  scene.add(fill);

  // ---- layers ----------------------------------------------------------------------------

  const LAYERS = [
    ['target', 'Target', '#b0b7c3', true],
    ['ports', 'Docking ports', '#ffffff', true],
    ['servicers', 'Servicers', SERVICER_COLORS[0], true],
    ['axes', 'Body axes', '#e5534b', true],
    ['trails', 'Trails', '#6ea8fe', true],
    ['holding', 'Holding radius r_hold', '#9aa4b2', true],
    ['cas', 'r_CAS / 2 around servicers', '#f0ad4e', true],
    ['obstacles', 'Obstacles', OBSTACLE_COLOR, true],
    ['corridors', 'Approach corridors', '#27b07f', true],
    ['lvlh', 'LVLH axes', '#9aa4b2', true],
    ['grid', 'Grid (local horizontal)', '#3a4250', true],
    ['labels', 'Labels', '#e6e9ef', true],
  ];
  const layerObjects = {};
  const layerOn = {};
  for (const [name, , , on] of LAYERS) {
    layerObjects[name] = [];
    layerOn[name] = on;
  }
  function inLayer(name, obj) {
    layerObjects[name].push(obj);
    obj.visible = layerOn[name];
    return obj;
  }

  function greatCircles(radius, color, opacity) {
    const group = new THREE.Group();
    const pts = [];
    for (let i = 0; i <= 96; i++) {
      const a = (i / 96) * Math.PI * 2;
      pts.push(new THREE.Vector3(Math.cos(a) * radius, Math.sin(a) * radius, 0));
    }
    const geom = new THREE.BufferGeometry().setFromPoints(pts);
    const mat = new THREE.LineBasicMaterial({ color, transparent: true, opacity, depthWrite: false });
    for (const rot of [[0, 0, 0], [Math.PI / 2, 0, 0], [0, Math.PI / 2, 0]]) {
      const loop = new THREE.Line(geom, mat);
      loop.rotation.set(rot[0], rot[1], rot[2]);
      group.add(loop);
    }
    return group;
  }

  function keepOutSphere(radius, color, opacity) {
    const group = new THREE.Group();
    const mesh = new THREE.Mesh(new THREE.SphereGeometry(radius, 40, 20),
      new THREE.MeshBasicMaterial({ color, transparent: true, opacity, depthWrite: false,
        side: THREE.DoubleSide }));
    mesh.renderOrder = 2;
    group.add(mesh);
    group.add(greatCircles(radius, color, Math.min(1, opacity * 4)));
    return group;
  }

  const bodies = [];

  // Target: box, edges, body axes, ports, corridors; turns with R_OT.
  const target = new THREE.Group();
  target.userData.body = { name: 'target', kind: 'target', id: 0 };
  scene.add(target);
  bodies.push(target);
  {
    const h = D.target.half_extents_m;
    const geom = new THREE.BoxGeometry(2 * h[0], 2 * h[1], 2 * h[2]);
    target.add(inLayer('target', new THREE.Mesh(geom,
      new THREE.MeshStandardMaterial({ color: 0xb0b7c3, metalness: 0.25, roughness: 0.6 }))));
    target.add(inLayer('target', new THREE.LineSegments(new THREE.EdgesGeometry(geom),
      new THREE.LineBasicMaterial({ color: 0x1b1f27 }))));
    target.add(inLayer('axes', new THREE.AxesHelper(1.8 * Math.max(h[0], h[1], h[2]))));
    const portGeom = new THREE.SphereGeometry(0.06 * D.keep_out.holding_radius_min_m, 16, 8);
    for (const s of SERVICERS) {
      const p = new THREE.Vector3(...s.docking_port_m);
      const dot = new THREE.Mesh(portGeom, new THREE.MeshBasicMaterial({ color: servicerColor(s.id) }));
      dot.position.copy(p);
      target.add(inLayer('ports', dot));
      const boom = new THREE.Line(new THREE.BufferGeometry().setFromPoints([new THREE.Vector3(), p]),
        new THREE.LineBasicMaterial({ color: servicerColor(s.id) }));
      target.add(inLayer('ports', boom));
      if (s.corridor) {
        // The cone from its apex (behind the port) to its mouth, and the MPC's inscribed
        // pyramid: its edges from the apex and its mouth polygon. Built along −y, then
        // turned onto the axis; a child of the target, so it tumbles with it.
        const c = s.corridor;
        const length = c.start_distance_m;
        const radius = length * Math.tan(c.half_angle_rad);
        const cone = new THREE.ConeGeometry(radius, length, 40, 1, true);
        cone.translate(0, -length / 2, 0); // apex at the origin, opening along −y
        const mesh = new THREE.Mesh(cone, new THREE.MeshBasicMaterial({ color: servicerColor(s.id),
          transparent: true, opacity: 0.14, side: THREE.DoubleSide, depthWrite: false }));
        const rim = [];
        for (let k = 0; k <= 64; k++) {
          const a = (k / 64) * Math.PI * 2;
          rim.push(new THREE.Vector3(radius * Math.cos(a), -length, radius * Math.sin(a)));
        }
        const lineMat = new THREE.LineBasicMaterial({ color: servicerColor(s.id), transparent: true, opacity: 0.7 });
        mesh.add(new THREE.Line(new THREE.BufferGeometry().setFromPoints(rim), lineMat));
        const toAxis = new THREE.Quaternion().setFromUnitVectors(new THREE.Vector3(0, -1, 0),
          new THREE.Vector3(...c.axis).normalize());
        const gen = [];
        const edges = c.pyramid_edges || [];
        if (edges.length >= 3) {
          // Edge directions are in the target body frame: into the cone's own frame, and out
          // to the mouth (axial distance `length`).
          const back = toAxis.clone().invert();
          const axis = new THREE.Vector3(...c.axis).normalize();
          const ends = edges.map((e) => {
            const d = new THREE.Vector3(...e);
            return d.multiplyScalar(length / d.dot(axis)).applyQuaternion(back);
          });
          ends.forEach((p, k) => gen.push(new THREE.Vector3(), p, p, ends[(k + 1) % ends.length]));
        } else {
          for (let k = 0; k < 4; k++) gen.push(new THREE.Vector3(), rim[k * 16]);
        }
        mesh.add(new THREE.LineSegments(new THREE.BufferGeometry().setFromPoints(gen),
          new THREE.LineBasicMaterial({ color: servicerColor(s.id) })));
        mesh.quaternion.copy(toAxis);
        mesh.position.set(...c.apex_m);
        mesh.userData.corridor = s.id;
        target.add(inLayer('corridors', mesh));
      }
    }
  }

  // Servicers: box, body axes, r_CAS / 2 sphere, trail, holding sphere.
  const rCas = D.keep_out.servicer_safety_distance_m;
  const servicerViews = SERVICERS.map((s) => {
    const color = servicerColor(s.id);
    const group = new THREE.Group();
    group.userData.body = { name: 'S' + s.id, kind: 'servicer', id: s.id };
    const h = s.half_extents_m;
    const geom = new THREE.BoxGeometry(2 * h[0], 2 * h[1], 2 * h[2]);
    group.add(inLayer('servicers', new THREE.Mesh(geom,
      new THREE.MeshStandardMaterial({ color, metalness: 0.2, roughness: 0.55 }))));
    group.add(inLayer('servicers', new THREE.LineSegments(new THREE.EdgesGeometry(geom),
      new THREE.LineBasicMaterial({ color: 0x0b0d12 }))));
    group.add(inLayer('axes', new THREE.AxesHelper(2.4 * Math.max(h[0], h[1], h[2]))));
    scene.add(group);
    bodies.push(group);
    // The r_CAS / 2 sphere keeps the world orientation (a sphere; its circles stay level).
    const cas = inLayer('cas', keepOutSphere(rCas / 2, color, 0.07));
    scene.add(cas);
    const pts = s.position_m.map((p) => new THREE.Vector3(num(p[0]), num(p[1]), num(p[2])));
    const trailGeom = new THREE.BufferGeometry().setFromPoints(pts);
    const future = inLayer('trails', new THREE.Line(trailGeom,
      new THREE.LineBasicMaterial({ color, transparent: true, opacity: 0.22 })));
    const past = inLayer('trails', new THREE.Line(trailGeom.clone(), new THREE.LineBasicMaterial({ color })));
    scene.add(future, past);
    const holding = inLayer('holding', keepOutSphere(1, color, 0.045));
    scene.add(holding);
    const label = document.createElement('span');
    label.textContent = 'S' + s.id;
    label.style.color = color;
    $('labels').appendChild(label);
    inLayer('labels', { set visible(v) { label.hidden = !v; }, get visible() { return !label.hidden; } });
    return { s, group, cas, past, holding, label, color };
  });

  // Obstacles, fixed in LVLH.
  for (const o of D.obstacles) {
    const sphere = inLayer('obstacles', keepOutSphere(o.radius_m, OBSTACLE_COLOR, 0.2));
    sphere.position.set(...o.center_m);
    scene.add(sphere);
  }

  // Extent of the run: every sample, the obstacles and the holding sphere.
  const box = new THREE.Box3();
  box.expandByPoint(new THREE.Vector3(1, 1, 1).multiplyScalar(D.keep_out.holding_radius_initial_m));
  box.expandByPoint(new THREE.Vector3(-1, -1, -1).multiplyScalar(D.keep_out.holding_radius_initial_m));
  for (const s of SERVICERS) {
    for (const p of s.position_m) {
      if (p.every((x) => Number.isFinite(x))) box.expandByPoint(new THREE.Vector3(...p));
    }
  }
  for (const o of D.obstacles) {
    box.expandByPoint(new THREE.Vector3(...o.center_m).addScalar(o.radius_m));
    box.expandByPoint(new THREE.Vector3(...o.center_m).addScalar(-o.radius_m));
  }
  const extent = box.getSize(new THREE.Vector3()).length() / 2;

  // LVLH axes at the target's centre, with labels at their ends.
  const axisLength = Math.max(2, 0.35 * extent);
  scene.add(inLayer('lvlh', new THREE.AxesHelper(axisLength)));
  const axisLabels = [['x radial', [axisLength * 1.08, 0, 0]], ['y along-track', [0, axisLength * 1.08, 0]],
    ['z normal', [0, 0, axisLength * 1.08]]].map(([text, p]) => {
    const span = document.createElement('span');
    span.className = 'axis';
    span.textContent = text;
    $('labels').appendChild(span);
    const holder = { span, at: new THREE.Vector3(...p), visible: true };
    inLayer('lvlh', { set visible(v) { holder.visible = v; }, get visible() { return holder.visible; } });
    return holder;
  });

  // A grid in the local horizontal plane (normal x) below the run.
  {
    const size = Math.max(4, Math.ceil(2.2 * Math.max(box.max.y - box.min.y, box.max.z - box.min.z)));
    const grid = new THREE.GridHelper(size, Math.min(80, size), 0x3a4250, 0x232a35);
    grid.rotation.z = Math.PI / 2; // the helper's y normal onto x
    const centre = box.getCenter(new THREE.Vector3());
    grid.position.set(box.min.x - 0.5, centre.y, centre.z);
    scene.add(inLayer('grid', grid));
  }

  // ---- camera framing --------------------------------------------------------------------

  // Look across the approach: the servicers' mean start, seen from the side with radial up,
  // so that the run reads from left to right.
  const up = new THREE.Vector3(1, 0, 0);
  const viewDir = (() => {
    const start = new THREE.Vector3();
    for (const s of SERVICERS) {
      const p = s.position_m[0];
      if (p.every((x) => Number.isFinite(x))) start.add(new THREE.Vector3(...p));
    }
    const h = start.addScaledVector(up, -start.dot(up));
    if (h.length() < 1e-6) return new THREE.Vector3(0.45, -0.55, 0.7).normalize();
    h.normalize();
    const side = new THREE.Vector3().crossVectors(up, h);
    const dir = side.clone().addScaledVector(up, 0.6).addScaledVector(h, 0.35).normalize();
    // Screen right is forward × up with forward = −dir: the start should be on the left.
    const right = new THREE.Vector3().crossVectors(dir.clone().negate(), up);
    if (right.dot(h) > 0) dir.addScaledVector(side, -2).normalize();
    return dir;
  })();

  /** The part of the window the panels leave free (px), where the framing centres the view. */
  function freeArea() {
    const w = canvas.clientWidth;
    const h = canvas.clientHeight;
    const left = Math.max($('info').getBoundingClientRect().right, $('inset').getBoundingClientRect().right) + 8;
    const right = $('servicers').getBoundingClientRect().left - 8;
    const bottom = $('timeline').getBoundingClientRect().top - 8;
    const ok = right - left > 0.3 * w && bottom > 0.5 * h;
    return ok ? { w, h, x0: left, x1: right, y0: 0, y1: bottom } : { w, h, x0: 0, x1: w, y0: 0, y1: h };
  }
  function applyViewOffset() {
    const a = freeArea();
    const dx = (a.x0 + a.x1) / 2 - a.w / 2;
    const dy = (a.y0 + a.y1) / 2 - a.h / 2;
    camera.setViewOffset(a.w, a.h, -dx, -dy, a.w, a.h);
    return a;
  }
  function frame(centre, radius) {
    const a = applyViewOffset();
    const tanV = Math.tan((camera.fov * Math.PI) / 360);
    const tanFree = Math.min(tanV * (a.y1 - a.y0) / a.h, tanV * camera.aspect * (a.x1 - a.x0) / a.w);
    const dist = (radius / Math.max(tanFree, 1e-3)) * 1.02;
    controls.target.copy(centre);
    camera.position.copy(centre).addScaledVector(viewDir, dist);
    camera.near = Math.max(0.01, dist / 2000);
    camera.far = dist * 50 + extent * 10;
    camera.updateProjectionMatrix();
    controls.update();
    requestRender();
  }
  const fitAll = () => frame(box.getCenter(new THREE.Vector3()), Math.max(1, extent));
  const fitTarget = () => frame(new THREE.Vector3(), 1.3 * D.keep_out.holding_radius_initial_m);

  // ---- panels ----------------------------------------------------------------------------

  $('title').textContent = 'rvdock · ' + D.scenario;
  $('subtitle').textContent = D.truth + ' truth · ' + SERVICERS.length + ' servicer' +
    (SERVICERS.length === 1 ? '' : 's') + ' · ' + (D.docked_all ? 'all docked' : 'not all docked') +
    (D.stride > 1 ? ' · every ' + D.stride + 'th of ' + D.source_samples + ' samples' : '');
  for (const [name, text, swatch] of LAYERS) {
    const label = document.createElement('label');
    const box = document.createElement('input');
    box.type = 'checkbox';
    box.checked = layerOn[name];
    box.dataset.layer = name;
    box.addEventListener('change', () => setLayer(name, box.checked));
    const sw = document.createElement('span');
    sw.className = 'swatch';
    sw.style.background = swatch;
    label.append(box, sw, document.createTextNode(text));
    $('layers').appendChild(label);
  }

  const fmt = (v, digits, unit) => (Number.isFinite(v) ? v.toFixed(digits) + ' ' + unit : '—');
  function statusClass(s) {
    if (s === 'solved' || s === 'measured' || s === 'none') return 'status-ok';
    if (s.startsWith('fallback') || s === 'stopped' || s === 'nav_lost' || s === 'lost') return 'status-bad';
    return 'status-warn';
  }
  const ROWS = [['dist', 'distance to port'], ['v', '|v|'], ['w', '|ω|'], ['f', '|f|'], ['tau', '|τ|'],
    ['hold', 'r_hold'], ['mpc', 'MPC'], ['nav', 'navigation'], ['fault', 'fault']];
  const cards = servicerViews.map((view) => {
    const card = document.createElement('article');
    card.className = 'card';
    card.dataset.servicer = view.s.id;
    const h = document.createElement('h2');
    const dot = document.createElement('span');
    dot.className = 'dot';
    dot.style.background = view.color;
    const tag = document.createElement('span');
    tag.className = 'tag';
    tag.textContent = view.s.t_dock_s !== null ? 'docked at ' + view.s.t_dock_s.toFixed(1) + ' s' : 'not docked';
    h.append(dot, document.createTextNode('Servicer ' + view.s.id), tag);
    const table = document.createElement('table');
    const cells = {};
    for (const [key, text] of ROWS) {
      const tr = table.insertRow();
      tr.insertCell().textContent = text;
      cells[key] = tr.insertCell();
      cells[key].dataset.field = key;
    }
    card.append(h, table);
    $('servicers').appendChild(card);
    return cells;
  });

  function updatePanels(f) {
    SERVICERS.forEach((s, i) => {
      const c = cards[i];
      c.dist.textContent = fmt(lerp(s.port_distance_m, f), 3, 'm');
      c.v.textContent = fmt(lerp(s.speed_mps, f), 3, 'm/s');
      c.w.textContent = fmt(lerp(s.angular_rate_radps, f), 3, 'rad/s');
      c.f.textContent = fmt(lerp(s.force_n, f), 1, 'N');
      c.tau.textContent = fmt(lerp(s.torque_nm, f), 2, 'N m');
      c.hold.textContent = fmt(lerp(s.holding_radius_m, f), 3, 'm');
      for (const [key, arr] of [['mpc', s.mpc_status], ['nav', s.nav_status], ['fault', s.fault]]) {
        const text = D.labels[arr[f.k]];
        c[key].textContent = text;
        c[key].className = statusClass(text);
      }
    });
  }

  // ---- inset: separations against time ---------------------------------------------------

  const pairs = [];
  for (let i = 0; i < SERVICERS.length; i++) {
    for (let j = i + 1; j < SERVICERS.length; j++) pairs.push([i, j]);
  }
  const series = pairs.length > 0
    ? pairs.map(([i, j], n) => ({
      name: 'S' + SERVICERS[i].id + '–S' + SERVICERS[j].id,
      color: PAIR_COLORS[n % PAIR_COLORS.length],
      y: T.map((_, k) => {
        const a = SERVICERS[i].position_m[k];
        const b = SERVICERS[j].position_m[k];
        return Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
      }),
    }))
    : SERVICERS.map((s) => ({ name: 'S' + s.id + ' to port', color: servicerColor(s.id),
      y: s.port_distance_m.map(num) }));
  $('inset-title').textContent = pairs.length > 0
    ? 'Servicer separations (m) against time, r_CAS dashed'
    : 'Distance to the port (m) against time';
  const inset = $('inset-plot');
  const ictx = inset.getContext('2d');
  const PAD = { l: 34, r: 8, t: 6, b: 18 };
  let yMax = pairs.length > 0 ? rCas * 1.5 : 1;
  for (const s of series) for (const v of s.y) if (Number.isFinite(v)) yMax = Math.max(yMax, v);
  yMax *= 1.05;
  const xOf = (t) => PAD.l + ((t - T0) / Math.max(T1 - T0, 1e-9)) * (inset.width - PAD.l - PAD.r);
  const yOf = (v) => inset.height - PAD.b - (v / yMax) * (inset.height - PAD.t - PAD.b);
  function niceStep(span, n) {
    const raw = span / n;
    const p = Math.pow(10, Math.floor(Math.log10(raw)));
    for (const m of [1, 2, 5, 10]) if (m * p >= raw) return m * p;
    return 10 * p;
  }
  function drawInset(t) {
    const w = inset.width;
    const h = inset.height;
    ictx.clearRect(0, 0, w, h);
    ictx.font = '10px system-ui, sans-serif';
    ictx.strokeStyle = '#2c3442';
    ictx.fillStyle = '#9aa4b2';
    ictx.lineWidth = 1;
    const ys = niceStep(yMax, 4);
    for (let v = 0; v <= yMax + 1e-9; v += ys) {
      ictx.beginPath(); ictx.moveTo(PAD.l, yOf(v)); ictx.lineTo(w - PAD.r, yOf(v)); ictx.stroke();
      ictx.textAlign = 'right'; ictx.textBaseline = 'middle';
      ictx.fillText(String(+v.toFixed(6)), PAD.l - 4, yOf(v));
    }
    const xs = niceStep(T1 - T0, 6);
    ictx.textAlign = 'center'; ictx.textBaseline = 'top';
    for (let v = Math.ceil(T0 / xs) * xs; v <= T1 + 1e-9; v += xs) {
      ictx.fillText(String(+v.toFixed(6)), xOf(v), h - PAD.b + 3);
    }
    if (pairs.length > 0) {
      ictx.setLineDash([4, 3]);
      ictx.strokeStyle = '#e5534b';
      ictx.beginPath(); ictx.moveTo(PAD.l, yOf(rCas)); ictx.lineTo(w - PAD.r, yOf(rCas)); ictx.stroke();
      ictx.setLineDash([]);
    }
    for (const s of series) {
      ictx.strokeStyle = s.color;
      ictx.lineWidth = 1.4;
      ictx.beginPath();
      let pen = false;
      for (let k = 0; k < N; k++) {
        const v = s.y[k];
        if (!Number.isFinite(v)) { pen = false; continue; }
        if (pen) ictx.lineTo(xOf(T[k]), yOf(v)); else ictx.moveTo(xOf(T[k]), yOf(v));
        pen = true;
      }
      ictx.stroke();
    }
    ictx.textAlign = 'right'; ictx.textBaseline = 'top';
    series.forEach((s, n) => {
      ictx.fillStyle = s.color;
      ictx.fillText(s.name, w - PAD.r - 2, PAD.t + 2 + 11 * n);
    });
    ictx.strokeStyle = '#ffffff';
    ictx.lineWidth = 1;
    ictx.beginPath(); ictx.moveTo(xOf(t), PAD.t); ictx.lineTo(xOf(t), h - PAD.b); ictx.stroke();
  }
  inset.addEventListener('click', (ev) => {
    const r = inset.getBoundingClientRect();
    const x = ((ev.clientX - r.left) / r.width) * inset.width;
    setTime(T0 + ((x - PAD.l) / (inset.width - PAD.l - PAD.r)) * (T1 - T0));
  });

  // ---- events ----------------------------------------------------------------------------

  const EVENTS = D.events.filter((e) => Number.isFinite(e.t_s));
  const eventSelect = $('events');
  EVENTS.forEach((e, i) => {
    const opt = document.createElement('option');
    opt.value = String(i);
    opt.textContent = e.t_s.toFixed(2) + ' s · ' + e.label;
    opt.title = e.detail;
    eventSelect.appendChild(opt);
    const tick = document.createElement('button');
    tick.type = 'button';
    tick.title = e.t_s.toFixed(2) + ' s: ' + e.label + ' — ' + e.detail;
    tick.style.left = (((e.t_s - T0) / Math.max(T1 - T0, 1e-9)) * 100).toFixed(3) + '%';
    tick.style.background = EVENT_COLORS[e.kind] || '#9aa4b2';
    tick.addEventListener('click', () => jumpToEvent(i));
    $('ticks').appendChild(tick);
  });
  if (D.events_dropped > 0) {
    const opt = document.createElement('option');
    opt.disabled = true;
    opt.textContent = '(' + D.events_dropped + ' more fault events, see summary.json)';
    eventSelect.appendChild(opt);
  }
  eventSelect.addEventListener('change', () => {
    if (eventSelect.value !== '') jumpToEvent(Number(eventSelect.value));
  });
  function jumpToEvent(i) {
    pause();
    const e = EVENTS[i];
    if (!e) return;
    setTime(e.t_s);
    eventSelect.value = String(i);
  }
  function stepEvent(dir) {
    const eps = 1e-6;
    const list = dir > 0 ? EVENTS.map((e, i) => [e, i]) : EVENTS.map((e, i) => [e, i]).reverse();
    const hit = list.find(([e]) => (dir > 0 ? e.t_s > now + eps : e.t_s < now - eps));
    if (hit) jumpToEvent(hit[1]);
  }

  // ---- state -----------------------------------------------------------------------------

  let now = T0;
  let playing = false;
  let speed = 1;
  let lastTick = 0;
  let renderQueued = false;
  const scrub = $('scrub');
  scrub.min = String(T0);
  scrub.max = String(T1);
  const tmp = new THREE.Vector3();

  function place(t) {
    const f = frameAt(t);
    slerp4(D.target.attitude_lvlh, f, target.quaternion);
    servicerViews.forEach((v) => {
      lerp3(v.s.position_m, f, v.group.position);
      slerp4(v.s.attitude_lvlh, f, v.group.quaternion);
      v.cas.position.copy(v.group.position);
      const r = lerp(v.s.holding_radius_m, f);
      v.holding.scale.setScalar(Number.isFinite(r) && r > 0 ? r : 1e-6);
      const upto = f.k + 1;
      v.past.geometry.setDrawRange(0, upto);
    });
    scene.updateMatrixWorld(true);
    updatePanels(f);
    drawInset(t);
    $('clock').textContent = 't = ' + t.toFixed(2) + ' s / ' + T1.toFixed(2) + ' s';
    scrub.value = String(t);
  }

  function drawLabels() {
    const w = canvas.clientWidth;
    const h = canvas.clientHeight;
    const show = (span, p, visible) => {
      tmp.copy(p).project(camera);
      const on = visible && tmp.z < 1 && Math.abs(tmp.x) < 1.2 && Math.abs(tmp.y) < 1.2;
      span.hidden = !on;
      if (on) {
        span.style.left = ((tmp.x + 1) / 2) * w + 'px';
        span.style.top = ((1 - tmp.y) / 2) * h + 'px';
      }
    };
    servicerViews.forEach((v) => show(v.label, v.group.position, layerOn.labels));
    axisLabels.forEach((a) => show(a.span, a.at, a.visible && layerOn.labels));
  }

  function render() {
    renderQueued = false;
    renderer.render(scene, camera);
    drawLabels();
  }
  function requestRender() {
    if (!renderQueued) {
      renderQueued = true;
      requestAnimationFrame(render);
    }
  }

  function setTime(t) {
    const c = Math.min(T1, Math.max(T0, Number(t)));
    now = Number.isFinite(c) ? c : T0;
    place(now);
    render();
    return now;
  }

  function tick(ms) {
    if (!playing) return;
    const dt = lastTick ? (ms - lastTick) / 1000 : 0;
    lastTick = ms;
    let t = now + dt * speed;
    if (t >= T1) { t = T1; pause(); }
    setTime(t);
    if (playing) requestAnimationFrame(tick);
  }
  function play() {
    if (playing) return;
    if (now >= T1) now = T0;
    playing = true;
    lastTick = 0;
    $('play').textContent = '❚❚';
    requestAnimationFrame(tick);
  }
  function pause() {
    playing = false;
    $('play').textContent = '▶';
  }
  function setSpeed(x) {
    const v = Number(x);
    if (Number.isFinite(v) && v > 0) speed = v;
    $('speed').value = String(speed);
    return speed;
  }
  function setLayer(name, on) {
    if (!(name in layerObjects)) throw new Error('no layer "' + name + '"; layers: ' + Object.keys(layerObjects).join(', '));
    layerOn[name] = !!on;
    for (const o of layerObjects[name]) o.visible = layerOn[name];
    const box = document.querySelector('#layers input[data-layer="' + name + '"]');
    if (box) box.checked = layerOn[name];
    render();
  }

  // ---- wiring ----------------------------------------------------------------------------

  function resize() {
    const w = window.innerWidth;
    const h = window.innerHeight;
    renderer.setSize(w, h, false);
    camera.aspect = w / Math.max(h, 1);
    applyViewOffset();
    camera.updateProjectionMatrix();
    requestRender();
  }
  window.addEventListener('resize', resize);
  controls.addEventListener('change', requestRender);
  scrub.addEventListener('input', () => { pause(); setTime(Number(scrub.value)); });
  $('play').addEventListener('click', () => (playing ? pause() : play()));
  $('start').addEventListener('click', () => { pause(); setTime(T0); });
  $('prev-event').addEventListener('click', () => stepEvent(-1));
  $('next-event').addEventListener('click', () => stepEvent(1));
  $('speed').addEventListener('change', () => setSpeed($('speed').value));
  $('fit').addEventListener('click', fitAll);
  $('focus').addEventListener('click', fitTarget);
  window.addEventListener('keydown', (ev) => {
    if (ev.target instanceof HTMLSelectElement || (ev.target instanceof HTMLInputElement && ev.target.type !== 'range')) return;
    const step = (dir) => { pause(); const f = frameAt(now); setTime(T[Math.min(N - 1, Math.max(0, f.k + (dir > 0 ? 1 : (f.a > 0 ? 0 : -1))))]); };
    if (ev.key === ' ') { ev.preventDefault(); playing ? pause() : play(); }
    else if (ev.key === 'ArrowRight') { ev.preventDefault(); step(1); }
    else if (ev.key === 'ArrowLeft') { ev.preventDefault(); step(-1); }
    else if (ev.key === 'Home') { pause(); setTime(T0); }
    else if (ev.key === 'End') { pause(); setTime(T1); }
    else if (ev.key === 'f' || ev.key === 'F') fitAll();
    else if (ev.key === 't' || ev.key === 'T') fitTarget();
  });

  /** `#t=SECONDS` in the address opens the replay at that time (the report pages link so). */
  function timeFromHash() {
    const m = /(?:^#|&)t=([-+0-9.eE]+)/.exec(window.location.hash);
    return m ? Number(m[1]) : NaN;
  }
  window.addEventListener('hashchange', () => {
    const t = timeFromHash();
    if (Number.isFinite(t)) { pause(); setTime(t); }
  });

  resize();
  fitAll();
  const t0 = timeFromHash();
  setTime(Number.isFinite(t0) ? t0 : T0);

  const toArray3 = (v) => [v.x, v.y, v.z];
  window.rvdockViewer = {
    ready: true,
    /** Milliseconds from the start of navigation to the first drawn frame. */
    loadMs: performance.now(),
    data: D,
    setTime,
    time: () => now,
    /** Every body as drawn: name, kind, id, LVLH position (m) and attitude [w, x, y, z]. */
    bodies: () => bodies.map((b) => {
      const q = b.getWorldQuaternion(new THREE.Quaternion());
      return { ...b.userData.body, position: toArray3(b.getWorldPosition(new THREE.Vector3())),
        quaternion: [q.w, q.x, q.y, q.z] };
    }),
    /** Bodies in the scene graph (the target and each servicer). */
    bodyCount: () => {
      let n = 0;
      scene.traverse((o) => { if (o.userData.body) n += 1; });
      return n;
    },
    corridorCount: () => {
      let n = 0;
      scene.traverse((o) => { if (o.userData.corridor) n += 1; });
      return n;
    },
    layers: () => Object.fromEntries(Object.keys(layerObjects).map((k) => [k, layerOn[k]])),
    setLayer,
    events: () => EVENTS.map((e) => ({ ...e })),
    jumpToEvent,
    /** The panel of servicer `id` as text, field → value. */
    panel: (id) => {
      const i = SERVICERS.findIndex((s) => s.id === id);
      if (i < 0) return null;
      return Object.fromEntries(Object.entries(cards[i]).map(([k, c]) => [k, c.textContent]));
    },
    play,
    pause,
    setSpeed,
    isPlaying: () => playing,
    render,
    fitAll,
    fitTarget,
  };
})();

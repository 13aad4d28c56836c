// The live view of formation_spy serve (docs/viewer.md): a Foxglove
// WebSocket protocol client (subprotocol foxglove.websocket.v1) that draws
// the latest state on a canvas, the trails and time-series plots of the
// whole run (the bridge's view/history for what came before the page was
// opened, then every state it gets). Messages only replace the latest
// state or extend the series; drawing happens at most once per animation
// frame, from that state, so the page never queues frames and never falls
// behind the stream.
'use strict';
(() => {
  const SUBPROTOCOL = 'foxglove.websocket.v1';
  const TOPICS = ['view/state', 'view/centre_path', 'formation/obstacles', 'formation/mission',
    'view/history'];
  const MODES = ['forward', 'reverse', 'heading'];
  const LAW_KINDS = ['none', 'constant', 'sinusoidal', 'waypoints'];  // Mission.law_kind
  const COLOUR = {
    forward: '#2e7d32', reverse: '#ef6c00', heading: '#1565c0', left: '#9e9e9e',
    lost: '#d32f2f', agent: '#6a1b9a', centre: '#000000', rstar: '#00897b',
    obstacle: '#546e7a', grid: '#e6e6e6', axis: '#c8c8c8',
  };
  const TABLE_ROWS = 64;  // the error table lists at most this many robots
  const FIXED_GLYPH_PX = 9;  // size of the fixed-pixel dart (CSS px; x1.2 to its tip)
  // Robots' colours in the plots (by rank of id).
  const PALETTE = ['#1f77b4', '#d62728', '#2ca02c', '#9467bd', '#8c564b', '#e377c2', '#7f7f7f',
    '#bcbd22', '#17becf', '#ff7f0e'];
  const PLOT_ROBOTS = 16;  // robots with plotted series (the first ones seen)
  const PLOT_FIELDS = ['v_mps', 'omega_radps', 'rho_e_m', 'phi_e_rad', 'theta_e_rad', 'tau_left_Nm',
    'tau_right_Nm'];
  const SERIES_BUDGET = 300000;  // numbers kept in the page's series, every series together
  const SERIES_MAX_POINTS = 8000;

  // What the page knows; tests read it (window.formationView).
  const view = {
    connected: false,
    loaded: false,       // a view/state has arrived (until then nothing of the run is shown)
    serverName: '',
    step: -1,
    simTime: 0,
    realTimeFactor: 0,
    world: 'waiting',
    rStar: 0,
    alpha: null,
    centre: null,
    robots: [],          // [{id, status, mode, x, y, theta, rho_e, phi_e, theta_e, ...}]
    counts: { active: 0, left: 0, lost: 0 },
    rejected: 0,
    footprint: null,     // robots' footprint radius [m] (null: unknown, no bodies drawn)
    contactsNow: 0,      // overlapping bodies in the latest tick
    obstacles: [],
    waypoints: [],
    centreLaw: null,     // the mission's centre law by name (law_kind)
    centrePath: [],
    messages: 0,         // message-data frames received
    framesDrawn: 0,      // canvas redraws
    lastDrawMs: 0,
    camera: null,        // {x, y, scale} of the last redraw: world point at the canvas centre, px per metre
    glyph: 'fixed',      // how robots were drawn in the last redraw: 'scale' (footprint) or 'fixed' (px)
    glyphRadiusPx: 0,    // the robots' drawn radius (canvas px): footprint x scale, or the fixed dart's
    formationErrors: null,  // {radius_m, gap_rad} of the latest state
    series: null,        // summary of the series: {t0, t1, points, fromHistory, histories, trailPoints}
    plots: {},           // per plot, what its last redraw showed: {t0, t1, y0, y1, points}
    statusMessages: [],  // server status messages (last few)
  };
  window.formationView = view;

  const canvas = document.getElementById('view');
  const ctx = canvas.getContext('2d');
  let showTrails = true;
  let glyphChoice = 'scale';  // the user's choice; 'scale' needs a footprint radius
  let dirty = true;
  let autoFit = true;
  let cam = { x: 0, y: 0, scale: 20 };  // world point at the canvas centre, px per metre
  let panelDue = 0;

  // ---- protocol ----------------------------------------------------------

  let ws = null;
  const subTopic = new Map();  // subscription id -> topic
  const decoder = new TextDecoder();

  function wsUrl() {
    const proto = location.protocol === 'https:' ? 'wss:' : 'ws:';
    return `${proto}//${location.host || '127.0.0.1:8765'}/`;
  }

  function connect() {
    ws = new WebSocket(wsUrl(), [SUBPROTOCOL]);
    ws.binaryType = 'arraybuffer';
    ws.onopen = () => {
      view.connected = true;
      store = newStore();  // a (re)connection: the bridge's history fills it again
      seriesDirty = true;
      dirty = true;
    };
    ws.onclose = () => {
      view.connected = false;
      subTopic.clear();
      historySub = 0;
      nextSubId = 1;
      dirty = true;
      setTimeout(connect, 1000);  // the bridge may come back (a new run on the same port)
    };
    ws.onerror = () => {};
    ws.onmessage = (ev) => {
      if (typeof ev.data === 'string') onText(ev.data);
      else onBinary(ev.data);
    };
  }

  let historySub = 0;  // subscription id of view/history (0: none)
  let nextSubId = 1;

  function onText(text) {
    let msg;
    try { msg = JSON.parse(text); } catch (e) { return; }
    if (msg.op === 'serverInfo') {
      view.serverName = msg.name || '';
    } else if (msg.op === 'advertise') {
      const subs = [];
      for (const ch of msg.channels || []) {
        if (!TOPICS.includes(ch.topic)) continue;
        const id = nextSubId++;
        subTopic.set(id, ch.topic);
        if (ch.topic === 'view/history') historySub = id;
        subs.push({ id, channelId: ch.id });
      }
      if (subs.length) ws.send(JSON.stringify({ op: 'subscribe', subscriptions: subs }));
    } else if (msg.op === 'status') {
      view.statusMessages.push(msg);
      if (view.statusMessages.length > 10) view.statusMessages.shift();
      document.getElementById('status-line').textContent = `server: ${msg.message}`;
    }
  }

  function onBinary(buf) {
    const dv = new DataView(buf);
    const op = dv.getUint8(0);
    if (op === 2) {  // time: shown only with a state (a time with nothing at it would mislead)
      if (view.loaded) view.simTime = Number(dv.getBigUint64(1, true)) / 1e9;
      return;
    }
    if (op !== 1) return;
    const topic = subTopic.get(dv.getUint32(1, true));
    if (!topic) return;
    let msg;
    try { msg = JSON.parse(decoder.decode(new Uint8Array(buf, 13))); } catch (e) { return; }
    view.messages++;
    if (topic === 'view/state') onState(msg);
    else if (topic === 'view/centre_path') view.centrePath = msg.points || [];
    else if (topic === 'formation/obstacles') view.obstacles = msg.obstacles || [];
    else if (topic === 'formation/mission') {
      view.waypoints = (msg.waypoints || []).map((w) => [w.x_m, w.y_m]);
      // by name (the bridge writes enums by name; a number is read too)
      view.centreLaw = typeof msg.law_kind === 'string' ? msg.law_kind :
        (LAW_KINDS[msg.law_kind] || String(msg.law_kind));
    } else if (topic === 'view/history') onHistory(msg);
    dirty = true;
  }

  function onState(s) {
    view.loaded = true;
    view.step = s.step;
    view.simTime = s.time_s;
    view.realTimeFactor = s.real_time_factor;
    view.world = s.world;
    view.rStar = s.r_star_m;
    view.alpha = s.alpha_m;
    view.centre = s.centre;
    view.counts = s.counts;
    view.rejected = s.rejected;
    view.footprint = Number.isFinite(s.footprint_radius_m) ? s.footprint_radius_m : null;
    view.contactsNow = s.contacts_now || 0;
    view.formationErrors = s.formation_errors || null;
    const r = s.robots;
    const robots = [];
    for (let i = 0; i < r.robot_id.length; i++) {
      const robot = {
        id: r.robot_id[i], status: r.status[i], mode: r.mode[i],
        x: r.x_m[i], y: r.y_m[i], theta: r.theta_rad[i],
        navX: r.nav_x_m[i], navY: r.nav_y_m[i],
        refX: r.ref_x_m[i], refY: r.ref_y_m[i], refTheta: r.ref_theta_rad[i],
        rho_e: r.rho_e_m[i], phi_e: r.phi_e_rad[i], theta_e: r.theta_e_rad[i],
        contact: r.in_contact ? r.in_contact[i] === true : false,
      };
      for (const f of PLOT_FIELDS) robot[f] = r[f] ? r[f][i] : null;
      robots.push(robot);
    }
    view.robots = robots;
    appendState(s);
  }

  // ---- the run's series: the bridge's history, then every state ----------
  // store.t: sample times; store.radius, store.gap: formation errors;
  // store.robots: id -> {x, y, plotted, v_mps, ...}: arrays aligned with t
  // (null: unknown). Bounded: above its budget every second sample goes.

  const newStore = () => ({ t: [], radius: [], gap: [], robots: new Map(), spacing: 0,
    fromHistory: 0, firstLive: null, histories: 0 });
  let store = newStore();
  let seriesDirty = true;

  function robotSeries(st, id) {
    let rs = st.robots.get(id);
    if (rs) return rs;
    let plotted = 0;
    for (const v of st.robots.values()) plotted += v.plotted ? 1 : 0;
    const n = st.t.length;
    rs = { x: new Array(n).fill(null), y: new Array(n).fill(null), plotted: plotted < PLOT_ROBOTS };
    if (rs.plotted) for (const f of PLOT_FIELDS) rs[f] = new Array(n).fill(null);
    st.robots.set(id, rs);
    return rs;
  }

  function capacity(st) {
    let per = 3;
    for (const rs of st.robots.values()) per += 2 + (rs.plotted ? PLOT_FIELDS.length : 0);
    return Math.max(64, Math.min(SERIES_MAX_POINTS, Math.floor(SERIES_BUDGET / per)));
  }

  function thin(st) {
    const even = (a) => { let n = 0; for (let i = 0; i < a.length; i += 2) a[n++] = a[i]; a.length = n; };
    const span = st.t[st.t.length - 1] - st.t[0];
    for (const a of [st.t, st.radius, st.gap]) even(a);
    for (const rs of st.robots.values()) {
      even(rs.x); even(rs.y);
      if (rs.plotted) for (const f of PLOT_FIELDS) even(rs[f]);
    }
    st.fromHistory = Math.ceil(st.fromHistory / 2);
    st.spacing = Math.max(2 * st.spacing, span / st.t.length);
  }

  // One sample: time t, formation errors fe, robots [{id, here, x, y, fields...}].
  function push(st, t, fe, robots) {
    const seen = new Set();
    for (const r of robots) {
      const rs = robotSeries(st, r.id);
      seen.add(r.id);
      rs.x.push(r.here ? r.x : null);
      rs.y.push(r.here ? r.y : null);
      if (rs.plotted) for (const f of PLOT_FIELDS) rs[f].push(r.here ? r[f] : null);
    }
    for (const [id, rs] of st.robots) {
      if (seen.has(id)) continue;
      rs.x.push(null); rs.y.push(null);
      if (rs.plotted) for (const f of PLOT_FIELDS) rs[f].push(null);
    }
    st.t.push(t);
    st.radius.push(fe ? fe.radius_m : null);
    st.gap.push(fe ? fe.gap_rad : null);
    while (st.t.length > capacity(st)) thin(st);
  }

  function appendState(s) {
    const t = s.time_s;
    const n = store.t.length;
    if (n && t < store.t[n - 1] - 1e-9) store = newStore();  // time went back: a new run
    else if (n && (t <= store.t[n - 1] || t - store.t[n - 1] < store.spacing)) return;
    const robots = view.robots.map((r) => ({ ...r, here: r.status === 'active' && Number.isFinite(r.x) }));
    push(store, t, s.formation_errors, robots);
    if (store.firstLive === null) store.firstLive = t;
    seriesDirty = true;
  }

  // The bridge's history of the run: replaces what came before its last
  // sample; the states received since then are kept after it. Once a
  // history reaches back to the first state this page received, the page
  // has the whole run and unsubscribes (the states carry it on).
  function onHistory(h) {
    const old = store;
    const st = newStore();
    st.t = h.t_s.slice();
    st.radius = h.radius_error_m.slice();
    st.gap = h.gap_error_rad.slice();
    st.spacing = h.spacing_s || 0;
    st.fromHistory = st.t.length;
    st.histories = old.histories + 1;
    st.firstLive = old.firstLive;
    for (const r of h.robots) {
      const rs = { x: r.x_m.slice(), y: r.y_m.slice(), plotted: 'rho_e_m' in r };
      if (rs.plotted) for (const f of PLOT_FIELDS) rs[f] = (r[f] || []).slice();
      st.robots.set(r.robot_id, rs);
    }
    const last = st.t.length ? st.t[st.t.length - 1] : -Infinity;
    for (let i = 0; i < old.t.length; i++) {
      if (old.t[i] <= last) continue;
      const robots = [];
      for (const [id, rs] of old.robots) {
        const r = { id, here: rs.x[i] !== null, x: rs.x[i], y: rs.y[i] };
        if (rs.plotted) for (const f of PLOT_FIELDS) r[f] = rs[f][i];
        robots.push(r);
      }
      push(st, old.t[i], old.radius[i] === null ? null : { radius_m: old.radius[i], gap_rad: old.gap[i] }, robots);
    }
    while (st.t.length > capacity(st)) thin(st);
    store = st;
    seriesDirty = true;
    const covered = st.firstLive !== null && last >= st.firstLive;
    if (covered && historySub && ws && ws.readyState === WebSocket.OPEN) {
      ws.send(JSON.stringify({ op: 'unsubscribe', subscriptionIds: [historySub] }));
      subTopic.delete(historySub);
      historySub = 0;
    }
  }

  // ---- drawing -------------------------------------------------------------

  function resize() {
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(1, Math.round(canvas.clientWidth * dpr));
    const h = Math.max(1, Math.round(canvas.clientHeight * dpr));
    if (canvas.width !== w || canvas.height !== h) {
      canvas.width = w;
      canvas.height = h;
      dirty = true;
    }
  }

  const sx = (x) => canvas.width / 2 + (x - cam.x) * cam.scale;
  const sy = (y) => canvas.height / 2 - (y - cam.y) * cam.scale;

  // formation/obstacles carries enums by name ("circle"); numbers are read too.
  const isCircle = (o) => o.shape === 1 || o.shape === 'circle';

  function influenceOutline(o) {
    const pts = [];
    const d = Math.max(0, o.influence_m);
    if (isCircle(o)) {
      for (let i = 0; i < 64; i++) {
        const a = (2 * Math.PI * i) / 64;
        pts.push([o.centre_x_m + (o.radius_m + d) * Math.cos(a), o.centre_y_m + (o.radius_m + d) * Math.sin(a)]);
      }
      return pts;
    }
    const c = [[o.half_x_m, o.half_y_m], [-o.half_x_m, o.half_y_m], [-o.half_x_m, -o.half_y_m], [o.half_x_m, -o.half_y_m]];
    for (let q = 0; q < 4; q++) {
      for (let i = 0; i <= 12; i++) {
        const a = (Math.PI / 2) * (q + i / 12);
        pts.push([o.centre_x_m + c[q][0] + d * Math.cos(a), o.centre_y_m + c[q][1] + d * Math.sin(a)]);
      }
    }
    return pts;
  }

  function fit() {
    let x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity;
    const add = (x, y) => {
      if (!Number.isFinite(x) || !Number.isFinite(y)) return;
      x0 = Math.min(x0, x); y0 = Math.min(y0, y); x1 = Math.max(x1, x); y1 = Math.max(y1, y);
    };
    for (const r of view.robots) add(r.x, r.y);
    for (const o of view.obstacles) for (const p of influenceOutline(o)) add(p[0], p[1]);
    for (const p of view.centrePath) add(p[0], p[1]);
    if (view.centre && view.rStar > 0) {
      add(view.centre.x_m - view.rStar, view.centre.y_m - view.rStar);
      add(view.centre.x_m + view.rStar, view.centre.y_m + view.rStar);
    }
    if (!Number.isFinite(x0)) return;
    const w = Math.max(x1 - x0, 4), h = Math.max(y1 - y0, 4);
    cam.x = (x0 + x1) / 2;
    cam.y = (y0 + y1) / 2;
    cam.scale = Math.min(canvas.width / (w * 1.15), canvas.height / (h * 1.15));
  }

  function gridStep() {
    const target = 60 / cam.scale;  // about 60 px between lines
    const p = Math.pow(10, Math.floor(Math.log10(target)));
    for (const m of [1, 2, 5, 10]) if (m * p >= target) return m * p;
    return 10 * p;
  }

  function drawGrid() {
    const step = gridStep();
    const wx0 = cam.x - canvas.width / 2 / cam.scale, wx1 = cam.x + canvas.width / 2 / cam.scale;
    const wy0 = cam.y - canvas.height / 2 / cam.scale, wy1 = cam.y + canvas.height / 2 / cam.scale;
    ctx.lineWidth = 1;
    ctx.strokeStyle = COLOUR.grid;
    ctx.fillStyle = '#999';
    ctx.font = `${11 * (window.devicePixelRatio || 1)}px sans-serif`;
    ctx.beginPath();
    for (let x = Math.ceil(wx0 / step) * step; x <= wx1; x += step) {
      ctx.moveTo(sx(x), 0); ctx.lineTo(sx(x), canvas.height);
    }
    for (let y = Math.ceil(wy0 / step) * step; y <= wy1; y += step) {
      ctx.moveTo(0, sy(y)); ctx.lineTo(canvas.width, sy(y));
    }
    ctx.stroke();
    for (let x = Math.ceil(wx0 / step) * step; x <= wx1; x += step) {
      ctx.fillText(`${+x.toFixed(6)} m`, sx(x) + 2, canvas.height - 4);
    }
  }

  function drawObstacles() {
    for (const o of view.obstacles) {
      ctx.fillStyle = COLOUR.obstacle;
      if (isCircle(o)) {
        ctx.beginPath();
        ctx.arc(sx(o.centre_x_m), sy(o.centre_y_m), o.radius_m * cam.scale, 0, 2 * Math.PI);
        ctx.fill();
      } else {
        ctx.fillRect(sx(o.centre_x_m - o.half_x_m), sy(o.centre_y_m + o.half_y_m),
          2 * o.half_x_m * cam.scale, 2 * o.half_y_m * cam.scale);
      }
      ctx.setLineDash([6, 4]);
      ctx.strokeStyle = COLOUR.obstacle;
      ctx.lineWidth = 1.5;
      ctx.beginPath();
      influenceOutline(o).forEach((p, i) => (i ? ctx.lineTo(sx(p[0]), sy(p[1])) : ctx.moveTo(sx(p[0]), sy(p[1]))));
      ctx.closePath();
      ctx.stroke();
      ctx.setLineDash([]);
    }
  }

  function robotColour(r) {
    if (r.status === 'lost') return COLOUR.lost;
    if (r.status === 'left') return COLOUR.left;
    return COLOUR[MODES[r.mode] || 'heading'];
  }

  function drawTrails() {
    if (!showTrails) return;
    // One path per colour: a stroke per robot would cost 1000 strokes.
    const byColour = new Map();
    for (const r of view.robots) {
      const rs = store.robots.get(r.id);
      if (!rs) continue;
      const c = robotColour(r);
      if (!byColour.has(c)) byColour.set(c, []);
      byColour.get(c).push(rs);
    }
    const from = view.robots.length > 200 ? Math.max(0, store.t.length - 40) : 0;  // short trails
    ctx.lineWidth = 1;
    ctx.globalAlpha = 0.35;
    for (const [c, list] of byColour) {
      ctx.strokeStyle = c;
      ctx.beginPath();
      for (const rs of list) {
        let open = false;
        for (let i = from; i < rs.x.length; i++) {
          if (rs.x[i] === null || rs.y[i] === null) { open = false; continue; }
          if (open) ctx.lineTo(sx(rs.x[i]), sy(rs.y[i]));
          else { ctx.moveTo(sx(rs.x[i]), sy(rs.y[i])); open = true; }
        }
      }
      ctx.stroke();
    }
    ctx.globalAlpha = 1;
  }

  function drawFormation() {
    const wp = view.waypoints;
    ctx.fillStyle = COLOUR.rstar;
    for (const w of wp) ctx.fillRect(sx(w[0]) - 2, sy(w[1]) - 2, 4, 4);
    const path = view.centrePath;
    if (path.length >= 2) {
      ctx.strokeStyle = COLOUR.centre;
      ctx.lineWidth = 1.5;
      ctx.beginPath();
      ctx.moveTo(sx(path[0][0]), sy(path[0][1]));
      for (const p of path) ctx.lineTo(sx(p[0]), sy(p[1]));
      if (view.centre) ctx.lineTo(sx(view.centre.x_m), sy(view.centre.y_m));
      ctx.stroke();
    }
    if (!view.centre) return;
    const cx = sx(view.centre.x_m), cy = sy(view.centre.y_m);
    if (view.rStar > 0) {
      ctx.strokeStyle = COLOUR.rstar;
      ctx.setLineDash([8, 5]);
      ctx.lineWidth = 1.5;
      ctx.beginPath();
      ctx.arc(cx, cy, view.rStar * cam.scale, 0, 2 * Math.PI);
      ctx.stroke();
      ctx.setLineDash([]);
    }
    ctx.fillStyle = COLOUR.centre;
    ctx.beginPath();
    ctx.arc(cx, cy, 4, 0, 2 * Math.PI);
    ctx.fill();
  }

  // Robots to scale (glyph 'scale', with a footprint radius): the footprint
  // outline in the robot's colour, a heading mark from the centre to the
  // rim and a dot at the centre; the disc is red while in contact. Fixed
  // glyphs ('fixed'): a dart of FIXED_GLYPH_PX whatever the zoom, over the
  // grey footprint disc when the radius is known.
  function drawRobots() {
    const many = view.robots.length > 200;
    const dpr = window.devicePixelRatio || 1;
    const scaled = glyphChoice === 'scale' && view.footprint !== null;
    const radiusPx = scaled ? view.footprint * cam.scale : FIXED_GLYPH_PX * dpr;
    view.glyph = scaled ? 'scale' : 'fixed';
    view.glyphRadiusPx = radiusPx;
    const size = many && !scaled ? 3 * dpr : radiusPx;
    ctx.font = `${12 * dpr}px sans-serif`;
    if (many) {  // one path per colour: circles to scale, squares otherwise
      const byColour = new Map();
      for (const r of view.robots) {
        if (!Number.isFinite(r.x) || !Number.isFinite(r.y)) continue;
        const c = robotColour(r);
        if (!byColour.has(c)) byColour.set(c, []);
        byColour.get(c).push(r);
      }
      for (const [c, list] of byColour) {
        ctx.fillStyle = c;
        ctx.strokeStyle = c;
        ctx.lineWidth = dpr;
        ctx.beginPath();
        for (const r of list) {
          if (scaled) {
            ctx.moveTo(sx(r.x) + size, sy(r.y));
            ctx.arc(sx(r.x), sy(r.y), size, 0, 2 * Math.PI);
          } else {
            ctx.rect(sx(r.x) - size / 2, sy(r.y) - size / 2, size, size);
          }
        }
        if (scaled) ctx.stroke(); else ctx.fill();
      }
      return;
    }
    for (const r of view.robots) {
      if (!Number.isFinite(r.x) || !Number.isFinite(r.y)) continue;
      const x = sx(r.x), y = sy(r.y);
      const colour = robotColour(r);
      const gone = r.status !== 'active';
      if (view.footprint !== null && !scaled) {
        // the body: the footprint disc, red while it touches a robot or an obstacle
        ctx.beginPath();
        ctx.arc(x, y, view.footprint * cam.scale, 0, 2 * Math.PI);
        ctx.fillStyle = r.contact ? 'rgba(211,47,47,0.35)' : 'rgba(120,120,120,0.12)';
        ctx.strokeStyle = r.contact ? COLOUR.lost : 'rgba(120,120,120,0.6)';
        ctx.lineWidth = r.contact ? 2 : 1;
        ctx.fill();
        ctx.stroke();
      }
      if (!gone && Number.isFinite(r.navX)) {
        // agent and reference, joined to the robot by a thin line
        ctx.strokeStyle = COLOUR.agent;
        ctx.globalAlpha = 0.5;
        ctx.lineWidth = 1;
        ctx.beginPath();
        ctx.moveTo(x, y);
        ctx.lineTo(sx(r.navX), sy(r.navY));
        ctx.stroke();
        ctx.globalAlpha = 1;
        ctx.fillStyle = COLOUR.agent;
        ctx.beginPath();
        ctx.arc(sx(r.navX), sy(r.navY), 3.5, 0, 2 * Math.PI);
        ctx.fill();
        const rx = sx(r.refX), ry = sy(r.refY);
        ctx.strokeStyle = '#555';
        ctx.beginPath();
        ctx.arc(rx, ry, 4.5, 0, 2 * Math.PI);
        ctx.moveTo(rx, ry);
        ctx.lineTo(rx + 9 * Math.cos(r.refTheta), ry - 9 * Math.sin(r.refTheta));
        ctx.stroke();
      }
      const c = Math.cos(r.theta), s = Math.sin(r.theta);
      if (scaled) {
        ctx.beginPath();
        ctx.arc(x, y, size, 0, 2 * Math.PI);
        ctx.fillStyle = r.contact ? 'rgba(211,47,47,0.35)' : colour;
        if (!r.contact) ctx.globalAlpha = 0.15;
        ctx.fill();
        ctx.globalAlpha = 1;
        ctx.strokeStyle = colour;
        ctx.lineWidth = 2 * dpr;
        ctx.setLineDash(gone ? [4 * dpr, 3 * dpr] : []);
        ctx.stroke();
        ctx.setLineDash([]);
        ctx.beginPath();  // heading mark, centre to rim
        ctx.moveTo(x, y);
        ctx.lineTo(x + c * size, y - s * size);
        ctx.stroke();
        ctx.beginPath();
        ctx.arc(x, y, 2.5 * dpr, 0, 2 * Math.PI);
        ctx.fillStyle = gone ? '#ffffff' : colour;
        ctx.fill();
      } else {
        // a dart pointing along the heading
        const pt = (f, l) => [x + (f * c - l * s) * size, y - (f * s + l * c) * size];
        ctx.beginPath();
        const a = pt(1.2, 0), b = pt(-0.8, 0.75), m = pt(-0.4, 0), d = pt(-0.8, -0.75);
        ctx.moveTo(a[0], a[1]); ctx.lineTo(b[0], b[1]); ctx.lineTo(m[0], m[1]); ctx.lineTo(d[0], d[1]);
        ctx.closePath();
        ctx.fillStyle = gone ? '#ffffff' : colour;
        ctx.strokeStyle = colour;
        ctx.lineWidth = 2;
        ctx.fill();
        ctx.stroke();
      }
      if (r.status === 'lost') {  // a cross over a lost robot
        const k = scaled ? size * 0.7 : size;
        ctx.strokeStyle = colour;
        ctx.lineWidth = 2;
        ctx.beginPath();
        ctx.moveTo(x - k, y - k); ctx.lineTo(x + k, y + k);
        ctx.moveTo(x + k, y - k); ctx.lineTo(x - k, y + k);
        ctx.stroke();
      }
      ctx.fillStyle = colour;
      const label = Math.max(size, 6 * dpr);
      ctx.fillText(gone ? `${r.id} ${r.status}` : `${r.id}`, x + label + 3, y - label);
    }
  }

  function draw() {
    const t0 = performance.now();
    resize();
    if (autoFit) fit();
    ctx.clearRect(0, 0, canvas.width, canvas.height);
    drawGrid();
    drawObstacles();
    drawTrails();
    drawFormation();
    drawRobots();
    view.camera = { x: cam.x, y: cam.y, scale: cam.scale };
    view.framesDrawn++;
    view.lastDrawMs = performance.now() - t0;
  }

  // ---- plots ---------------------------------------------------------------

  // id, title, unit, and the series: per plotted robot a field, or the formation's
  const PLOTS = [
    { id: 'rho_e', title: 'tracking error ρe', unit: 'm', field: 'rho_e_m' },
    { id: 'phi_e', title: 'tracking error φe', unit: 'rad', field: 'phi_e_rad' },
    { id: 'theta_e', title: 'tracking error θe', unit: 'rad', field: 'theta_e_rad' },
    { id: 'radius', title: 'formation radius error max|r−r*|', unit: 'm', formation: 'radius' },
    { id: 'gap', title: 'formation angle error max|gap−2π/N|', unit: 'rad', formation: 'gap' },
    { id: 'speed', title: 'speed v', unit: 'm/s', field: 'v_mps' },
    { id: 'yaw_rate', title: 'yaw rate ω', unit: 'rad/s', field: 'omega_radps' },
    { id: 'torque', title: 'wheel torques, left — right - -', unit: 'N m', field: 'tau_left_Nm', field2: 'tau_right_Nm' },
  ];
  let plotsDue = 0;

  function robotPalette() {
    const ids = [...store.robots.keys()].filter((id) => store.robots.get(id).plotted).sort((a, b) => a - b);
    return ids.map((id, k) => ({ id, colour: PALETTE[k % PALETTE.length] }));
  }

  function drawPlots() {
    const st = store;
    const n = st.t.length;
    let trailPoints = 0;
    const trailStart = {};  // robot id -> time of its trail's first point
    for (const [id, rs] of st.robots) {
      for (let i = 0; i < rs.x.length; i++) {
        if (rs.x[i] === null) continue;
        trailPoints++;
        if (!(id in trailStart)) trailStart[id] = st.t[i];
      }
    }
    view.series = { t0: n ? st.t[0] : null, t1: n ? st.t[n - 1] : null, points: n,
      fromHistory: st.fromHistory, histories: st.histories, firstLive: st.firstLive, trailPoints,
      trailStart };
    const pal = robotPalette();
    document.getElementById('plot-legend').innerHTML = pal.map((p) =>
      `<span><i style="background:${p.colour}"></i>${p.id}</span>`).join(' ');
    if (!n) return;
    for (const p of PLOTS) {
      const canvas = document.getElementById(`plot-${p.id}`);
      if (!canvas) continue;
      const series = [];
      if (p.formation) {
        series.push({ y: p.formation === 'radius' ? st.radius : st.gap, colour: '#000' });
      } else {
        for (const { id, colour } of pal) {
          const rs = st.robots.get(id);
          series.push({ y: rs[p.field], colour });
          if (p.field2) series.push({ y: rs[p.field2], colour, dash: true });
        }
      }
      view.plots[p.id] = window.formationPlots.draw(canvas, {
        title: p.title, unit: p.unit, t: st.t, series, t0: st.t[0], t1: st.t[n - 1] });
    }
  }

  // ---- text panel and test hooks -------------------------------------------

  const fmt = (v, d) => (v === null || v === undefined || !Number.isFinite(v) ? '–' : v.toFixed(d));

  function updatePanel() {
    document.getElementById('clock').textContent = `t = ${fmt(view.simTime, 2)} s`;
    document.getElementById('rtf').textContent = view.realTimeFactor > 0 ? `×${fmt(view.realTimeFactor, 2)}` : '';
    const conn = document.getElementById('conn');
    conn.textContent = !view.connected ? 'disconnected, retrying…' : !view.loaded ? 'loading the run…' :
      (view.world === 'gone' ? 'run finished' : view.world);
    conn.className = view.connected ? '' : 'bad';
    document.getElementById('s-time').textContent = `${fmt(view.simTime, 2)} s`;
    document.getElementById('s-step').textContent = view.step >= 0 ? String(view.step) : '–';
    document.getElementById('s-rtf').textContent = view.realTimeFactor > 0 ? fmt(view.realTimeFactor, 2) : '–';
    document.getElementById('s-world').textContent = view.world;
    document.getElementById('s-law').textContent = view.centreLaw === null ? '–' : view.centreLaw;
    document.getElementById('s-radius').textContent = `${fmt(view.alpha, 3)} m / ${view.rStar > 0 ? fmt(view.rStar, 3) + ' m' : '–'}`;
    const c = view.counts;
    document.getElementById('s-counts').textContent = `${c.active} active, ${c.left} left, ${c.lost} lost`;
    document.getElementById('s-rejected').textContent = String(view.rejected);
    document.getElementById('s-contacts').textContent = view.footprint === null ? '–' :
      `${view.contactsNow} now (footprint r = ${fmt(view.footprint, 3)} m)`;
    const fe = view.formationErrors;
    document.getElementById('s-formation').textContent = fe ?
      `${fmt(fe.radius_m, 3)} m / ${fmt(fe.gap_rad * 180 / Math.PI, 1)}°` : '–';
    document.getElementById('glyph').textContent = view.footprint === null ? 'Size: px' :
      (glyphChoice === 'scale' ? 'Size: to scale' : 'Size: fixed px');
    const rows = view.robots.slice(0, TABLE_ROWS).map((r) => {
      const state = r.status === 'active' ? (MODES[r.mode] || '–') : r.status;
      return `<tr class="${r.status}"><td>${r.id}</td><td>${state}</td><td>${fmt(r.rho_e, 3)}</td>` +
        `<td>${fmt(r.phi_e, 3)}</td><td>${fmt(r.theta_e, 3)}</td></tr>`;
    });
    document.querySelector('#robots tbody').innerHTML = rows.join('');
    document.getElementById('more').textContent =
      view.robots.length > TABLE_ROWS ? `(${view.robots.length - TABLE_ROWS} more robots not listed)` : '';
    const b = document.body.dataset;
    b.connected = String(view.connected);
    b.robots = String(view.robots.length);
    b.simTime = String(view.simTime);
    b.step = String(view.step);
    b.lost = view.robots.filter((r) => r.status === 'lost').map((r) => r.id).join(',');
    b.left = view.robots.filter((r) => r.status === 'left').map((r) => r.id).join(',');
    b.contacts = String(view.contactsNow);
    b.loaded = String(view.loaded);
    b.glyph = view.glyph;
  }

  function frame(now) {
    if (dirty) {
      dirty = false;
      draw();
    }
    if (now >= panelDue) {  // the HTML panel at most 5 times a second
      panelDue = now + 200;
      updatePanel();
    }
    if (seriesDirty && now >= plotsDue) {  // the plots at most 4 times a second
      plotsDue = now + 250;
      seriesDirty = false;
      drawPlots();
    }
    requestAnimationFrame(frame);
  }

  // ---- pan and zoom --------------------------------------------------------

  let drag = null;
  canvas.addEventListener('pointerdown', (e) => {
    drag = { x: e.clientX, y: e.clientY };
    canvas.setPointerCapture(e.pointerId);
    canvas.classList.add('dragging');
  });
  canvas.addEventListener('pointermove', (e) => {
    if (!drag) return;
    const dpr = window.devicePixelRatio || 1;
    cam.x -= ((e.clientX - drag.x) * dpr) / cam.scale;
    cam.y += ((e.clientY - drag.y) * dpr) / cam.scale;
    drag = { x: e.clientX, y: e.clientY };
    autoFit = false;
    dirty = true;
  });
  const endDrag = () => { drag = null; canvas.classList.remove('dragging'); };
  canvas.addEventListener('pointerup', endDrag);
  canvas.addEventListener('pointercancel', endDrag);
  canvas.addEventListener('wheel', (e) => {
    e.preventDefault();
    const dpr = window.devicePixelRatio || 1;
    const rect = canvas.getBoundingClientRect();
    const px = (e.clientX - rect.left) * dpr, py = (e.clientY - rect.top) * dpr;
    const wx = cam.x + (px - canvas.width / 2) / cam.scale;
    const wy = cam.y - (py - canvas.height / 2) / cam.scale;
    cam.scale = Math.min(5000, Math.max(0.05, cam.scale * Math.exp(-e.deltaY * 0.0015)));
    cam.x = wx - (px - canvas.width / 2) / cam.scale;
    cam.y = wy + (py - canvas.height / 2) / cam.scale;
    autoFit = false;
    dirty = true;
  }, { passive: false });
  const refit = () => { autoFit = true; dirty = true; };
  const toggleTrails = () => { showTrails = !showTrails; dirty = true; };
  const toggleGlyph = () => { glyphChoice = glyphChoice === 'scale' ? 'fixed' : 'scale'; dirty = true; panelDue = 0; };
  document.getElementById('fit').addEventListener('click', refit);
  document.getElementById('trails').addEventListener('click', toggleTrails);
  document.getElementById('glyph').addEventListener('click', toggleGlyph);
  window.addEventListener('keydown', (e) => {
    if (e.key === 'f' || e.key === 'F') refit();
    if (e.key === 't' || e.key === 'T') toggleTrails();
    if (e.key === 'g' || e.key === 'G') toggleGlyph();
  });
  window.addEventListener('resize', () => { dirty = true; seriesDirty = true; });

  document.getElementById('ws-url').textContent = wsUrl();
  connect();
  requestAnimationFrame(frame);
})();

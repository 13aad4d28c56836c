// Run controls of the live page (docs/viewer.md#run-control): pause, step,
// resume and pace of a live lockstep run, or play, pause, seek and speed of
// a recording (formation_spy serve --recording). They are Foxglove
// WebSocket parameters (run.* or playback.*), set over a connection of
// their own, so Foxglove's Parameters panel does the same. A refused
// control (a client not on loopback) comes back as an error status, shown
// next to the controls.
'use strict';
(function () {
  const SUBPROTOCOL = 'foxglove.websocket.v1';
  const state = {
    mode: 'none',      // 'live' (run.*), 'recording' (playback.*), 'none' (not yet known)
    params: {},        // latest parameter values by name
    errors: [],        // error status messages received, newest last
    connected: false,
  };
  window.formationControls = state;

  const bar = document.createElement('div');
  bar.id = 'run-controls';
  bar.style.cssText = 'position:absolute;left:8px;bottom:8px;display:flex;gap:6px;' +
      'align-items:center;font:13px ui-monospace,monospace;background:rgba(255,255,255,0.85);' +
      'padding:4px 6px;border-radius:4px';
  const el = (tag, attrs, text) => {
    const e = document.createElement(tag);
    Object.assign(e, attrs || {});
    if (text) e.textContent = text;
    return e;
  };
  const pauseBtn = el('button', {id: 'ctl-pause', title: 'pause or resume (key space)'}, 'Pause');
  const stepBtn = el('button', {id: 'ctl-step', title: 'one sample forward while paused (key S)'},
                     'Step');
  const paceLabel = el('label', {htmlFor: 'ctl-pace'}, 'pace');
  const pace = el('input', {id: 'ctl-pace', type: 'number', min: '0', step: 'any',
                            title: 'sim seconds per wall second (0: as fast as it goes)'});
  pace.style.width = '5em';
  const seek = el('input', {id: 'ctl-seek', type: 'range', min: '0', max: '1', step: 'any',
                            title: 'seek (sim time)'});
  seek.style.width = '14em';
  const seekText = el('span', {id: 'ctl-time'});
  const message = el('span', {id: 'ctl-message'});
  message.style.color = '#d32f2f';
  for (const e of [pauseBtn, stepBtn, paceLabel, pace, seek, seekText, message]) bar.appendChild(e);
  bar.hidden = true;
  (document.querySelector('main') || document.body).appendChild(bar);

  let ws = null;
  let requestId = 0;
  const send = (msg) => { if (ws && ws.readyState === WebSocket.OPEN) ws.send(JSON.stringify(msg)); };
  const set = (name, value) =>
    send({op: 'setParameters', id: `ctl-${++requestId}`, parameters: [{name, value}]});

  function render() {
    const p = state.params;
    const live = state.mode === 'live';
    bar.hidden = state.mode === 'none';
    stepBtn.hidden = !live;
    seek.hidden = live;
    seekText.hidden = live;
    paceLabel.textContent = live ? 'pace' : 'speed';
    if (live) {
      pauseBtn.textContent = p['run.paused'] ? 'Resume' : 'Pause';
      stepBtn.disabled = !p['run.paused'];
      if (document.activeElement !== pace && p['run.pace'] !== undefined) {
        pace.value = p['run.pace'] < 0 ? '' : String(p['run.pace']);
        pace.placeholder = 'own';
      }
      document.body.dataset.paused = String(!!p['run.paused']);
    } else if (state.mode === 'recording') {
      pauseBtn.textContent = p['playback.playing'] ? 'Pause' : 'Play';
      if (document.activeElement !== pace) pace.value = String(p['playback.speed']);
      seek.min = String(p['playback.start_s']);
      seek.max = String(p['playback.end_s']);
      if (!seekDragging) seek.value = String(p['playback.time_s']);
      seekText.textContent = `${Number(p['playback.time_s']).toFixed(2)} / ` +
          `${Number(p['playback.end_s']).toFixed(2)} s`;
      document.body.dataset.paused = String(!p['playback.playing']);
      document.body.dataset.playbackTime = String(p['playback.time_s']);
    }
    document.body.dataset.controlMode = state.mode;
  }

  let seekDragging = false;
  seek.addEventListener('input', () => { seekDragging = true; });
  seek.addEventListener('change', () => {
    seekDragging = false;
    set('playback.time_s', Number(seek.value));
  });
  pauseBtn.addEventListener('click', () => {
    if (state.mode === 'live') set('run.paused', !state.params['run.paused']);
    else if (state.mode === 'recording') set('playback.playing', !state.params['playback.playing']);
  });
  stepBtn.addEventListener('click', () => set('run.step', 1));
  pace.addEventListener('change', () => {
    const v = Number(pace.value);
    if (!Number.isFinite(v)) return;
    set(state.mode === 'live' ? 'run.pace' : 'playback.speed', v);
  });
  document.addEventListener('keydown', (ev) => {
    if (ev.target instanceof HTMLInputElement) return;
    if (ev.key === ' ') { pauseBtn.click(); ev.preventDefault(); }
    if ((ev.key === 's' || ev.key === 'S') && state.mode === 'live') stepBtn.click();
  });

  function connect() {
    const proto = location.protocol === 'https:' ? 'wss:' : 'ws:';
    ws = new WebSocket(`${proto}//${location.host || '127.0.0.1:8765'}/`, [SUBPROTOCOL]);
    ws.onopen = () => { state.connected = true; };
    ws.onclose = () => { state.connected = false; };
    ws.onmessage = (ev) => {
      if (typeof ev.data !== 'string') return;
      let m;
      try { m = JSON.parse(ev.data); } catch (e) { return; }
      if (m.op === 'serverInfo') {
        if ((m.capabilities || []).includes('parameters')) {
          send({op: 'getParameters', parameterNames: [], id: 'ctl-initial'});
          send({op: 'subscribeParameterUpdates', parameterNames: []});
        }
      } else if (m.op === 'parameterValues') {
        for (const p of m.parameters || []) state.params[p.name] = p.value;
        if ('run.paused' in state.params) state.mode = 'live';
        else if ('playback.playing' in state.params) state.mode = 'recording';
        message.textContent = '';
        render();
      } else if (m.op === 'status' && m.level === 2) {
        state.errors.push(m.message);
        message.textContent = m.message;
      }
    };
  }
  connect();
})();

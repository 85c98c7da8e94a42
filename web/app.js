// The tool library's page: the fleet (#/) and one tool (#/tools/ROBOT/TOOL),
// drawn from tcpcal-server's read-only JSON API and refreshed by polling.
// Plain JavaScript, no framework: two views, a table and a few SVG plots do
// not need one, and the page must work from the server alone.
//
// Every name, note and id from the API is text: it goes into the page
// through esc() (HTML strings) or textContent, never as markup.
'use strict';

(() => {
  // ---- Settings -----------------------------------------------------------

  // How often the open view is fetched again: ?poll_ms=N in the page's
  // address (before the #), 250 ms to 10 min; 3 s by default.
  const POLL_MS = (() => {
    const value = Number(new URLSearchParams(location.search).get('poll_ms'));
    return Number.isFinite(value) && value >= 250 && value <= 600000 ?
        value : 3000;
  })();
  // Records asked for per page of a list (the API's page_size): the
  // server's largest page by default, so that a 1,000-tool fleet is one
  // request; ?page_size=N in the page's address (1 to 1000) to change it.
  const PAGE_SIZE = (() => {
    const value = Number(new URLSearchParams(location.search).get('page_size'));
    return Number.isInteger(value) && value >= 1 && value <= 1000 ? value : 1000;
  })();
  const TOKEN_KEY = 'tcpcal.token';
  // Rows of the fleet's table drawn at first, and added per "Show more".
  const PAGE_ROWS = 200;

  const state = {
    token: sessionStorage.getItem(TOKEN_KEY) || '',
    route: null,
    generation: 0,      // bumped on every route change; stale answers lose
    timer: 0,
    lastSuccess: 0,     // Date.now() of the last answer
    failingSince: 0,    // Date.now() of the first failure in a row
    inFlight: false,    // a refresh is running
    again: false,       // another was asked for meanwhile
    fleet: null,        // {tools: [...], text}
    fleetDrawn: false,  // the first table drawn (performance mark)
    fleetFetched: 0,    // performance.now() when its list first arrived
    limit: 0,           // rows of the fleet's table shown
    tool: null,         // {records: [...], text}
  };

  const $ = (id) => document.getElementById(id);

  // ---- Formatting ---------------------------------------------------------

  const ESCAPES = {'&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;',
                   "'": '&#39;'};
  function esc(value) {
    return String(value).replace(/[&<>"']/g, (c) => ESCAPES[c]);
  }

  function mm(value, digits = 3) {
    if (!Number.isFinite(value)) return '—';
    const text = value.toFixed(digits);
    return /^-0\.?0*$/.test(text) ? text.slice(1) : text;  // no "-0.000"
  }

  // The TCP's standard deviations (covariance diagonal), or null.
  function stddev(record) {
    const c = record.tcp_covariance || [];
    if (c.length !== 9) return null;
    return [Math.sqrt(c[0]), Math.sqrt(c[4]), Math.sqrt(c[8])];
  }

  function savedAt(record) {
    return Number(record.saved_at_us) / 1000;  // int64 arrives as a string
  }

  function pad(n) {
    return String(n).padStart(2, '0');
  }

  function localTime(ms) {
    const d = new Date(ms);
    return `${d.getFullYear()}-${pad(d.getMonth() + 1)}-${pad(d.getDate())} ` +
        `${pad(d.getHours())}:${pad(d.getMinutes())}`;
  }

  function clock(ms) {
    const d = new Date(ms);
    return `${pad(d.getHours())}:${pad(d.getMinutes())}:${pad(d.getSeconds())}`;
  }

  function ago(ms) {
    const s = Math.max(0, (Date.now() - ms) / 1000);
    if (s < 90) return 'just now';
    if (s < 5400) return `${Math.round(s / 60)} min ago`;
    if (s < 129600) return `${Math.round(s / 3600)} h ago`;
    return `${Math.round(s / 86400)} d ago`;
  }

  function kindName(kind) {
    return {RECORD_KIND_CALIBRATION: 'calibration', RECORD_KIND_CAD: 'CAD',
            RECORD_KIND_DELETION: 'deletion'}[kind] || 'unknown';
  }

  function methodName(method) {
    return String(method || '').replace(/^METHOD_/, '').toLowerCase()
        .replace(/_/g, ' ');
  }

  function outliers(record) {
    return Math.max(0, (record.pose_count || 0) - (record.inlier_count || 0));
  }

  // The tool frame as KUKA A, B, C (degrees), where the record has one.
  function frameText(record) {
    const abc = record.tool_frame && record.tool_frame.kuka_abc;
    if (!abc) return '—';
    return `${mm(abc.a, 2)}, ${mm(abc.b, 2)}, ${mm(abc.c, 2)}`;
  }

  function toolHref(robot, tool) {
    return `#/tools/${encodeURIComponent(robot)}/${encodeURIComponent(tool)}`;
  }

  // What needs an engineer's eye, most severe first.
  function problems(record) {
    const found = [];
    const drift = record.drift || {};
    if (drift.exceeds_limit) {
      found.push({key: 'drift', text: 'drift over limit', severity: 3});
    }
    if (outliers(record) > 0) {
      found.push({key: 'outliers', text: `${outliers(record)} outliers`,
                  severity: 2});
    }
    if (record.kind === 'RECORD_KIND_CAD') {
      found.push({key: 'cad', text: 'CAD, not calibrated', severity: 1});
    } else if (!stddev(record)) {
      found.push({key: 'nosigma', text: 'no uncertainty', severity: 1});
    }
    return found;
  }

  function severity(record) {
    return problems(record).reduce((s, p) => Math.max(s, p.severity), 0);
  }

  function badges(record) {
    const found = problems(record);
    if (found.length === 0) return '<span class="badge ok">OK</span>';
    return found.map((p) => `<span class="badge ${p.key}">${esc(p.text)}</span>`)
        .join(' ');
  }

  // ---- The API ------------------------------------------------------------

  // The server could not be reached at all (no answer, or a proxy's 502).
  class Unreachable extends Error {}

  // The server answered with an error ({code, status, message}).
  class ApiError extends Error {
    constructor(httpStatus, body, text) {
      super((body && body.message) || text || `HTTP ${httpStatus}`);
      this.httpStatus = httpStatus;
      this.status = (body && body.status) || '';
    }
  }

  async function get(path) {
    const headers = {Accept: 'application/json'};
    if (state.token) headers.Authorization = `Bearer ${state.token}`;
    let response;
    let text;
    try {
      response = await fetch(path, {headers, cache: 'no-cache'});
      text = await response.text();
    } catch (error) {
      throw new Unreachable(error.message || String(error));
    }
    let body = null;
    try {
      body = JSON.parse(text);
    } catch (error) {
      body = null;
    }
    if (response.ok && body) return {body, text};
    if (!body && [502, 503, 504].includes(response.status)) {
      throw new Unreachable(`HTTP ${response.status} from a proxy`);
    }
    throw new ApiError(response.status, body, text);
  }

  // Every page of a paginated list: the server answers next_page_token
  // while there is more.
  async function getAll(path, field) {
    const items = [];
    const texts = [];
    let token = '';
    for (let page = 0; page < 10000; ++page) {
      const separator = path.includes('?') ? '&' : '?';
      const url = `${path}${separator}page_size=${PAGE_SIZE}` +
          (token ? `&page_token=${encodeURIComponent(token)}` : '');
      const {body, text} = await get(url);
      items.push(...(body[field] || []));
      texts.push(text);
      token = body.next_page_token || '';
      if (!token) break;
    }
    return {items, text: texts.join('\n')};
  }

  // ---- Routing ------------------------------------------------------------

  function parseRoute() {
    const hash = location.hash || '#/';
    const tool = /^#\/tools\/([^/?]+)\/([^/?]+)\/?$/.exec(hash);
    if (tool) {
      try {
        return {view: 'tool', robot: decodeURIComponent(tool[1]),
                tool: decodeURIComponent(tool[2])};
      } catch (error) {
        return {view: 'fleet', error: `Not a tool address: ${hash}`};
      }
    }
    const query = new URLSearchParams(hash.split('?')[1] || '');
    return {
      view: 'fleet',
      robot: query.get('robot') || '',
      tool: query.get('tool') || '',
      attention: query.get('attention') === '1',
      sort: query.get('sort') || 'robot',
      dir: query.get('dir') === 'desc' ? -1 : 1,
    };
  }

  // The fleet view's filters and sort, written back into the address so
  // that it can be linked (without a new history entry per keystroke).
  function saveFleetRoute() {
    const r = state.route;
    const query = new URLSearchParams();
    if (r.robot) query.set('robot', r.robot);
    if (r.tool) query.set('tool', r.tool);
    if (r.attention) query.set('attention', '1');
    if (r.sort !== 'robot') query.set('sort', r.sort);
    if (r.dir < 0) query.set('dir', 'desc');
    const text = query.toString();
    history.replaceState(null, '', `#/${text ? '?' + text : ''}`);
  }

  function crumbs(parts) {
    $('crumbs').innerHTML = parts.map((p) => p.href ?
        `<a href="${esc(p.href)}">${esc(p.text)}</a>` :
        `<span>${esc(p.text)}</span>`).join(' <span class="sep">›</span> ');
  }

  function navigate() {
    state.route = parseRoute();
    state.generation += 1;
    state.tool = null;
    const view = $('view');
    view.classList.remove('stale');
    if (state.route.view === 'tool') {
      crumbs([{text: 'Fleet', href: '#/'}, {text: state.route.robot},
              {text: state.route.tool}]);
      document.title = `tcpcal · ${state.route.robot}/${state.route.tool}`;
      view.innerHTML = '<p class="loading">Loading the tool’s history…</p>';
    } else {
      state.limit = PAGE_ROWS;
      crumbs([{text: 'Fleet'}]);
      document.title = 'tcpcal · fleet';
      buildFleetView(view);
      if (state.fleet) drawFleet();
    }
    refresh();
  }

  // ---- Polling and the server's reachability -------------------------------

  // One fetch at a time: a refresh asked for while one runs (a route
  // change, the tab shown again) follows it.
  async function refresh() {
    if (state.inFlight) {
      state.again = true;
      return;
    }
    state.inFlight = true;
    clearTimeout(state.timer);
    const generation = state.generation;
    let poll = true;
    try {
      if (state.route.view === 'tool') {
        await refreshTool(generation);
      } else {
        await refreshFleet(generation);
      }
      if (generation === state.generation) reached();
    } catch (error) {
      if (generation !== state.generation) {
        // The view changed meanwhile: its own refresh follows.
      } else if (error instanceof Unreachable) {
        unreachable(error);
      } else if (error instanceof ApiError &&
                 (error.httpStatus === 401 || error.httpStatus === 403)) {
        reached();
        askForToken(error);
        poll = false;  // resumes once a token is given
      } else if (error instanceof ApiError) {
        reached();
        showError(error);
      } else {
        console.error(error);
      }
    } finally {
      state.inFlight = false;
    }
    if (state.again) {
      state.again = false;
      refresh();
    } else if (poll) {
      state.timer = setTimeout(refresh, POLL_MS);
    }
  }

  function reached() {
    state.lastSuccess = Date.now();
    state.failingSince = 0;
    $('unreachable').hidden = true;
    $('view').classList.remove('stale');
    $('live').textContent = `Updated ${clock(state.lastSuccess)} · every ` +
        `${POLL_MS >= 1000 ? POLL_MS / 1000 + ' s' : POLL_MS + ' ms'}`;
    $('live').className = 'live ok';
  }

  function unreachable(error) {
    if (!state.failingSince) state.failingSince = Date.now();
    const banner = $('unreachable');
    const since = clock(state.failingSince);
    const shown = state.lastSuccess ?
        `The page shows what the server said at ${clock(state.lastSuccess)}.` :
        'Nothing could be loaded yet.';
    banner.textContent = `The tcpcal server at ${location.host} is ` +
        `unreachable (since ${since}: ${error.message}). ${shown} ` +
        `Trying again every ${Math.round(POLL_MS / 100) / 10} s.`;
    banner.hidden = false;
    $('view').classList.add('stale');
    $('live').textContent = 'Server unreachable';
    $('live').className = 'live down';
  }

  function showError(error) {
    const view = $('view');
    let box = view.querySelector('.api-error');
    if (!box) {
      box = document.createElement('p');
      box.className = 'banner error api-error';
      view.prepend(box);
    }
    const what = error.status === 'UNAVAILABLE' ?
        'The server answers, but its tool library is unavailable: ' : '';
    box.textContent = what + error.message;
  }

  function clearError() {
    const box = $('view').querySelector('.api-error');
    if (box) box.remove();
  }

  function askForToken(error) {
    const form = $('token-form');
    $('token-why').textContent = error.httpStatus === 401 ?
        `The tool library needs a token of role reader or above: ${error.message}` :
        `This token may not read the tool library (${error.message}); ` +
        'give one of role reader or above.';
    form.hidden = false;
    $('token-input').focus();
  }

  function setUpTokenForm() {
    $('token-form').addEventListener('submit', (event) => {
      event.preventDefault();
      state.token = $('token-input').value.trim();
      sessionStorage.setItem(TOKEN_KEY, state.token);
      $('token-input').value = '';
      $('token-form').hidden = true;
      refresh();
    });
  }

  // ---- The fleet ------------------------------------------------------------

  const COLUMNS = [
    {key: 'robot', title: 'Robot'},
    {key: 'tool', title: 'Tool'},
    {key: 'revision', title: 'Rev', num: true},
    {key: 'x', title: 'x', num: true, unit: 'mm'},
    {key: 'y', title: 'y', num: true, unit: 'mm'},
    {key: 'z', title: 'z', num: true, unit: 'mm'},
    {key: 'sigma', title: 'σ x, y, z', num: true, unit: 'mm'},
    {key: 'frame', title: 'Frame A, B, C', unit: '°', frame: true},
    {key: 'time', title: 'Calibrated', num: true},
    {key: 'rms', title: 'RMS', num: true, unit: 'mm'},
    {key: 'poses', title: 'Poses', num: true},
    {key: 'outliers', title: 'Outliers', num: true},
    {key: 'drift', title: 'Drift', num: true, unit: 'mm'},
    {key: 'drift_sigmas', title: 'Drift', num: true, unit: 'σ'},
    {key: 'state', title: 'State', num: true},
  ];

  const SORT_VALUE = {
    robot: (r) => r.robot,
    tool: (r) => r.tool,
    revision: (r) => Number(r.revision),
    x: (r) => (r.tcp || {}).x || 0,
    y: (r) => (r.tcp || {}).y || 0,
    z: (r) => (r.tcp || {}).z || 0,
    sigma: (r) => {
      const s = stddev(r);
      return s ? Math.max(...s) : Infinity;
    },
    frame: (r) => frameText(r),
    time: savedAt,
    rms: (r) => r.rms_residual_mm || 0,
    poses: (r) => r.pose_count || 0,
    outliers,
    drift: (r) => (r.drift || {}).distance_mm || 0,
    drift_sigmas: (r) => (r.drift || {}).sigmas || 0,
    state: severity,
  };

  function buildFleetView(view) {
    const r = state.route;
    view.innerHTML = `
      ${r.error ? `<p class="banner error">${esc(r.error)}</p>` : ''}
      <section class="summary" id="fleet-summary"></section>
      <form class="filters" id="filters" role="search">
        <label>Robot <input id="filter-robot" list="robots" autocomplete="off"
               placeholder="any" value="${esc(r.robot)}"></label>
        <datalist id="robots"></datalist>
        <label>Tool <input id="filter-tool" autocomplete="off"
               placeholder="any" value="${esc(r.tool)}"></label>
        <label class="check"><input id="filter-attention" type="checkbox"
               ${r.attention ? 'checked' : ''}> only tools that need attention</label>
        <span id="shown" class="shown"></span>
      </form>
      <div class="table-wrap">
      <table id="fleet" class="fleet">
        <caption class="sr">Every robot's tools, their current TCP and last
          calibration</caption>
        <thead><tr>${COLUMNS.map((c) => `
          <th scope="col" class="${c.num ? 'num' : ''}${c.frame ? ' frame' : ''}"
              data-key="${c.key}">
            <button type="button">${esc(c.title)}${c.unit ?
                `<span class="unit"> ${esc(c.unit)}</span>` : ''}</button>
          </th>`).join('')}</tr></thead>
        <tbody id="fleet-rows"></tbody>
      </table>
      </div>
      <p class="more" id="more" hidden><span id="more-text"></span>
        <button type="button" id="show-more"></button>
        <button type="button" id="show-all"></button></p>`;
    $('show-more').addEventListener('click', () => {
      state.limit += PAGE_ROWS;
      drawFleet();
    });
    $('show-all').addEventListener('click', () => {
      state.limit = Infinity;
      drawFleet();
    });
    view.querySelector('#filters').addEventListener('submit',
        (event) => event.preventDefault());
    for (const [id, key] of [['filter-robot', 'robot'], ['filter-tool', 'tool']]) {
      $(id).addEventListener('input', (event) => {
        state.route[key] = event.target.value;
        saveFleetRoute();
        drawFleet();
      });
    }
    $('filter-attention').addEventListener('change', (event) => {
      state.route.attention = event.target.checked;
      saveFleetRoute();
      drawFleet();
    });
    for (const th of view.querySelectorAll('#fleet th')) {
      th.querySelector('button').addEventListener('click', () => {
        const key = th.dataset.key;
        state.route.dir = state.route.sort === key ? -state.route.dir : 1;
        state.route.sort = key;
        saveFleetRoute();
        drawFleet();
      });
    }
  }

  async function refreshFleet(generation) {
    const {items, text} = await getAll('/api/v1/tools', 'tools');
    if (!state.fleetFetched) state.fleetFetched = performance.now();
    if (generation !== state.generation) return;
    clearError();
    // Drawn again only when the answer changed: typing and scrolling are
    // left alone by the polls.
    if (state.fleet && state.fleet.text === text) return;
    state.fleet = {tools: items, text};
    drawFleet();
  }

  function matches(text, filter) {
    return !filter || text.toLowerCase().includes(filter.toLowerCase());
  }

  function fleetRow(r) {
    const s = stddev(r);
    const tcp = r.tcp || {};
    const drift = r.drift || {};
    const t = savedAt(r);
    const over = drift.exceeds_limit;
    const classes = [over ? 'over' : '', outliers(r) ? 'outliers' : '']
        .filter(Boolean).join(' ');
    const driftTitle = drift.has_previous ?
        `from revision ${drift.previous_revision}; limit ` +
        `${mm(drift.limit_mm, 2)} mm or ${mm(drift.limit_sigmas, 1)} σ` :
        'first record';
    return `<tr class="${classes}" data-robot="${esc(r.robot)}" ` +
        `data-tool="${esc(r.tool)}">` +
        `<td>${esc(r.robot)}</td>` +
        `<td><a href="${esc(toolHref(r.robot, r.tool))}">${esc(r.tool)}</a></td>` +
        `<td class="num">${esc(r.revision)}</td>` +
        `<td class="num">${mm(tcp.x)}</td><td class="num">${mm(tcp.y)}</td>` +
        `<td class="num">${mm(tcp.z)}</td>` +
        `<td class="num">${s ? s.map((v) => mm(v)).join(', ') : '—'}</td>` +
        `<td class="num frame">${esc(frameText(r))}</td>` +
        `<td class="num" title="${esc(new Date(t).toISOString())}">` +
        `${esc(localTime(t))} <span class="ago">${esc(ago(t))}</span></td>` +
        `<td class="num">${mm(r.rms_residual_mm)}</td>` +
        `<td class="num">${esc(r.pose_count || 0)}</td>` +
        `<td class="num">${esc(outliers(r))}</td>` +
        `<td class="num" title="${esc(driftTitle)}">` +
        `${drift.has_previous ? mm(drift.distance_mm) : '—'}</td>` +
        `<td class="num">${drift.has_previous ? mm(drift.sigmas, 1) : '—'}</td>` +
        `<td class="state">${badges(r)}</td></tr>`;
  }

  function drawFleet() {
    const body = $('fleet-rows');
    if (!body || !state.fleet) return;
    const r = state.route;
    const tools = state.fleet.tools;
    const robots = [...new Set(tools.map((t) => t.robot))];
    const shown = tools.filter((t) => matches(t.robot, r.robot) &&
        matches(t.tool, r.tool) && (!r.attention || severity(t) > 0));
    const value = SORT_VALUE[r.sort] || SORT_VALUE.robot;
    shown.sort((a, b) => {
      const va = value(a);
      const vb = value(b);
      const order = va < vb ? -1 : va > vb ? 1 : 0;
      return order * r.dir || (a.robot < b.robot ? -1 : a.robot > b.robot ? 1 :
          a.tool < b.tool ? -1 : a.tool > b.tool ? 1 : 0);
    });
    // A large fleet's first paint comes from its first rows; the others
    // are a click away (a 1,000-row table takes seconds to lay out in a
    // busy browser).
    const visible = shown.slice(0, state.limit);
    body.innerHTML = shown.length ? visible.map(fleetRow).join('') :
        `<tr class="empty"><td colspan="${COLUMNS.length}">${tools.length ?
            'No tool matches the filters.' :
            'The tool library is empty: save a calibration with ' +
            '<code>tcpcal solve --server HOST:PORT --save LOG.csv</code>.'}` +
        '</td></tr>';
    // The frame's column only when some tool has a calibrated frame.
    $('fleet').classList.toggle('no-frame', !tools.some((t) => t.tool_frame));
    for (const th of document.querySelectorAll('#fleet th')) {
      th.setAttribute('aria-sort', th.dataset.key !== r.sort ? 'none' :
          r.dir > 0 ? 'ascending' : 'descending');
    }
    $('robots').innerHTML = robots.map((name) =>
        `<option value="${esc(name)}"></option>`).join('');
    $('shown').textContent = shown.length === tools.length ?
        `${tools.length} tools` : `${shown.length} of ${tools.length} tools`;
    const more = $('more');
    more.hidden = visible.length === shown.length;
    $('more-text').textContent =
        `The first ${visible.length} of ${shown.length} tools in this order.`;
    $('show-more').textContent = `Show ${Math.min(PAGE_ROWS,
        shown.length - visible.length)} more`;
    $('show-all').textContent = `Show all ${shown.length}`;
    const drifted = tools.filter((t) => (t.drift || {}).exceeds_limit).length;
    const withOutliers = tools.filter((t) => outliers(t) > 0).length;
    // The counts that need attention are buttons: they filter the table
    // down to those tools.
    const attention = (count, cls, text) => count ?
        `<button type="button" class="card ${cls} attention" ` +
        `title="Show only the tools that need attention"><b>${count}</b> ` +
        `${text}</button>` :
        `<div class="card good"><b>0</b> ${text}</div>`;
    $('fleet-summary').innerHTML =
        `<div class="card"><b>${tools.length}</b> tools on ` +
        `<b>${robots.length}</b> robots</div>` +
        attention(drifted, 'bad',
            'drifted over the limit at their last calibration') +
        attention(withOutliers, 'warn',
            'with outliers in their last calibration');
    for (const button of $('fleet-summary').querySelectorAll('.attention')) {
      button.addEventListener('click', () => {
        state.route.attention = true;
        $('filter-attention').checked = true;
        saveFleetRoute();
        drawFleet();
      });
    }
    document.title = `tcpcal · fleet (${tools.length} tools)`;
    if (!state.fleetDrawn) {
      state.fleetDrawn = true;
      // For the browser test's measurement of the first paint: the table's
      // DOM is in; the frame after the next one has painted it.
      const drawn = performance.now();
      requestAnimationFrame(() => setTimeout(() => {
        performance.mark('tcpcal-fleet-painted');
        window.tcpcalFleetDrawn = {ms: performance.now(), domMs: drawn,
                                   fetchedMs: state.fleetFetched,
                                   rows: visible.length};
      }, 0));
    }
  }

  // ---- One tool ---------------------------------------------------------------

  async function refreshTool(generation) {
    const {robot, tool} = state.route;
    const path = `/api/v1/tools/${encodeURIComponent(robot)}/` +
        `${encodeURIComponent(tool)}/history`;
    let result;
    try {
      result = await getAll(path, 'records');
    } catch (error) {
      if (error instanceof ApiError && error.httpStatus === 404 &&
          generation === state.generation) {
        state.tool = null;
        $('view').innerHTML = `<p class="banner error">${esc(error.message)}</p>` +
            '<p><a href="#/">Back to the fleet</a></p>';
        return;
      }
      throw error;
    }
    if (generation !== state.generation) return;
    clearError();
    if (state.tool && state.tool.text === result.text) return;
    state.tool = {records: result.items, text: result.text};
    drawTool();
  }

  function drawTool() {
    const {robot, tool} = state.route;
    const records = state.tool.records;
    const calibrations = records.filter((r) => r.kind !== 'RECORD_KIND_DELETION');
    const last = records[records.length - 1];
    const current = calibrations[calibrations.length - 1];
    const deleted = last && last.kind === 'RECORD_KIND_DELETION';
    const view = $('view');
    view.innerHTML = `
      <h1>${esc(tool)} <span class="on">on</span> ${esc(robot)}
        ${current && !deleted ? badges(current) : ''}</h1>
      ${deleted ? `<p class="banner deleted" id="deleted-banner">Deleted at ` +
          `revision ${esc(last.revision)}, ${esc(localTime(savedAt(last)))}` +
          `${last.note ? ` (“${esc(last.note)}”)` : ''}. Its history stays ` +
          'in the library; the record below is the last before the deletion.' +
          '</p>' : ''}
      <section class="summary" id="tool-summary"></section>
      <section>
        <h2>TCP over the revisions <span class="unit">mm, ±2σ bands</span></h2>
        <div id="tcp-plot" class="plots"></div>
      </section>
      <section>
        <h2>Drift between revisions</h2>
        <div class="table-wrap"><table class="drift" id="drift-table"></table></div>
      </section>
      <section>
        <h2>Residual per pose, latest calibration <span class="unit">mm, tip miss</span></h2>
        <div id="residual-plot" class="plots"></div>
      </section>
      <section>
        <h2>Revisions</h2>
        <div class="table-wrap"><table class="revisions" id="revisions"></table></div>
      </section>`;
    if (current) drawToolSummary(current);
    drawTcpPlot($('tcp-plot'), records);
    drawDriftTable($('drift-table'), records);
    drawResiduals($('residual-plot'),
        [...calibrations].reverse().find((r) => (r.residuals || []).length));
    drawRevisions($('revisions'), records);
  }

  function drawToolSummary(r) {
    const s = stddev(r);
    const tcp = r.tcp || {};
    const drift = r.drift || {};
    const card = (label, value, cls = '') =>
        `<div class="card ${cls}"><span class="label">${esc(label)}</span>` +
        `<span class="value">${value}</span></div>`;
    const axes = ['x', 'y', 'z'].map((a, i) =>
        `${a} ${mm(tcp[a])}${s ? ` ± ${mm(2 * s[i])}` : ''}`).join('<br>');
    $('tool-summary').innerHTML = [
      card(`TCP, revision ${r.revision} (±2σ)`, axes),
      r.tool_frame ? card('Frame A, B, C (°)', esc(frameText(r))) : '',
      card('Calibrated', `${esc(localTime(savedAt(r)))}<br>` +
          `<span class="ago">${esc(ago(savedAt(r)))}</span>`),
      card('RMS / mean / max', `${mm(r.rms_residual_mm)} / ` +
          `${mm(r.mean_residual_mm)} / ${mm(r.max_residual_mm)} mm`),
      card('Poses', `${esc(r.pose_count || 0)}, ${esc(outliers(r))} outliers`,
          outliers(r) ? 'warn' : ''),
      card('Drift from the previous', drift.has_previous ?
          `${mm(drift.distance_mm)} mm, ${mm(drift.sigmas, 1)} σ` : 'first record',
          drift.exceeds_limit ? 'bad' : ''),
      card('Method', `${esc(methodName(r.method))} (${esc(kindName(r.kind))})` +
          `${r.source ? `<br><span class="ago">${esc(r.source)}</span>` : ''}`),
    ].join('');
  }

  // ---- SVG plots ------------------------------------------------------------

  const SVG = 'http://www.w3.org/2000/svg';

  function svg(tag, attributes = {}, parent = null, text = '') {
    const node = document.createElementNS(SVG, tag);
    for (const [name, value] of Object.entries(attributes)) {
      node.setAttribute(name, value);
    }
    if (text) node.textContent = text;
    if (parent) parent.appendChild(node);
    return node;
  }

  // About five round steps over [low, high], and the decimals they need.
  function ticks(low, high) {
    const raw = (high - low) / 4;
    const power = Math.pow(10, Math.floor(Math.log10(raw)));
    const step = [1, 2, 2.5, 5, 10].map((m) => m * power)
        .find((s) => s >= raw) || raw;
    let digits = 0;
    while (digits < 6 && Math.abs(Math.round(step * 10 ** digits) -
                                  step * 10 ** digits) > 1e-6) {
      ++digits;
    }
    const values = [];
    for (let v = Math.ceil(low / step) * step; v <= high + step * 1e-9;
         v += step) {
      values.push(v);
    }
    return {values, digits};
  }

  function drawTcpPlot(container, records) {
    const points = records.filter((r) => r.kind !== 'RECORD_KIND_DELETION' &&
        r.tcp);
    if (points.length === 0) {
      container.innerHTML = '<p class="hint">No TCP recorded.</p>';
      return;
    }
    const revisions = records.map((r) => Number(r.revision));
    const first = Math.min(...revisions);
    const lastRevision = Math.max(...revisions);
    const W = 760;
    const H = 150;
    const left = 64;
    const right = 16;
    const top = 12;
    const bottom = 26;
    const px = (rev) => first === lastRevision ? (left + W - right) / 2 :
        left + (rev - first) / (lastRevision - first) * (W - left - right);
    ['x', 'y', 'z'].forEach((axis, index) => {
      const rows = points.map((r) => {
        const s = stddev(r);
        return {rev: Number(r.revision), value: r.tcp[axis] || 0,
                sigma: s ? s[index] : 0, record: r};
      });
      let low = Math.min(...rows.map((p) => p.value - 2 * p.sigma));
      let high = Math.max(...rows.map((p) => p.value + 2 * p.sigma));
      const span = Math.max(high - low, 0.01);
      low -= span * 0.1;
      high += span * 0.1;
      if (high - low < 0.012) {
        const mid = (high + low) / 2;
        low = mid - 0.006;
        high = mid + 0.006;
      }
      const py = (v) => top + (high - v) / (high - low) * (H - top - bottom);
      const plot = svg('svg', {viewBox: `0 0 ${W} ${H}`, class: 'plot',
                               role: 'img', 'data-axis': axis,
                               'aria-label': `TCP ${axis} over the revisions`});
      const grid = ticks(low, high);
      for (const v of grid.values) {
        svg('line', {x1: left, x2: W - right, y1: py(v), y2: py(v),
                     class: 'grid'}, plot);
        svg('text', {x: left - 6, y: py(v) + 4, class: 'tick', 'text-anchor': 'end'},
            plot, v.toFixed(grid.digits));
      }
      svg('text', {x: 14, y: (H - bottom + top) / 2, class: 'axis-name',
                   'text-anchor': 'middle'}, plot, axis);
      for (const r of records) {
        const x = px(Number(r.revision));
        svg('text', {x, y: H - 8, class: 'tick', 'text-anchor': 'middle'}, plot,
            String(r.revision));
        if (r.kind === 'RECORD_KIND_DELETION') {
          svg('line', {x1: x, x2: x, y1: top, y2: H - bottom, class: 'deletion'},
              plot);
          if (index === 0) {
            svg('text', {x: x + 4, y: top + 10, class: 'deletion-label'}, plot,
                'deleted');
          }
        }
      }
      // The ±2σ band: upper edge forward, lower edge back.
      if (rows.some((p) => p.sigma > 0)) {
        const upper = rows.map((p) => `${px(p.rev)},${py(p.value + 2 * p.sigma)}`);
        const lower = rows.slice().reverse()
            .map((p) => `${px(p.rev)},${py(p.value - 2 * p.sigma)}`);
        if (rows.length === 1) {
          const p = rows[0];
          svg('rect', {x: px(p.rev) - 6, width: 12, y: py(p.value + 2 * p.sigma),
                       height: Math.max(1, py(p.value - 2 * p.sigma) -
                           py(p.value + 2 * p.sigma)), class: 'band'}, plot);
        } else {
          svg('polygon', {points: [...upper, ...lower].join(' '), class: 'band'},
              plot);
        }
      }
      if (rows.length > 1) {
        svg('polyline', {points: rows.map((p) => `${px(p.rev)},${py(p.value)}`)
            .join(' '), class: 'line'}, plot);
      }
      for (const p of rows) {
        const over = (p.record.drift || {}).exceeds_limit;
        const dot = svg('circle', {cx: px(p.rev), cy: py(p.value), r: over ? 5 : 3.5,
                                   class: over ? 'point over' : 'point'}, plot);
        svg('title', {}, dot, `revision ${p.rev}: ${axis} = ${mm(p.value)} mm` +
            `${p.sigma ? ` ± ${mm(2 * p.sigma)} (2σ)` : ''}` +
            `${over ? ', drift over the limit' : ''}` +
            `, ${localTime(savedAt(p.record))}`);
      }
      container.appendChild(plot);
    });
  }

  function drawResiduals(container, record) {
    if (!record) {
      container.innerHTML = '<p class="hint">No per-pose residuals in this ' +
          'tool’s records (saved without a solve, or by an older server).</p>';
      return;
    }
    const residuals = record.residuals;
    const W = 760;
    const H = 200;
    const left = 64;
    const right = 16;
    const top = 30;
    const bottom = 30;
    // Outliers are often 10-100 times the inliers' misses: the axis is
    // sized for the inliers and taller bars are cut, their value written
    // on top.
    const distance = (r) => r.distance_mm || 0;
    const inliers = residuals.filter((r) => !r.outlier).map(distance);
    const largest = Math.max(...residuals.map(distance), 1e-3);
    const inlierTop = Math.max(...inliers, record.rms_residual_mm || 0, 1e-3);
    const high = largest > 4 * inlierTop ? 2.5 * inlierTop : largest * 1.1;
    const py = (v) => top + (high - v) / high * (H - top - bottom);
    const slot = (W - left - right) / residuals.length;
    const plot = svg('svg', {viewBox: `0 0 ${W} ${H}`, class: 'plot', role: 'img',
                             'data-revision': record.revision,
                             'aria-label': 'Tip miss per pose of the latest calibration'});
    const grid = ticks(0, high);
    for (const v of grid.values) {
      svg('line', {x1: left, x2: W - right, y1: py(v), y2: py(v), class: 'grid'},
          plot);
      svg('text', {x: left - 6, y: py(v) + 4, class: 'tick', 'text-anchor': 'end'},
          plot, v.toFixed(grid.digits));
    }
    const every = Math.ceil(residuals.length / 20);
    let stagger = false;
    residuals.forEach((r, i) => {
      const x = left + i * slot;
      const cut = distance(r) > high;
      const y = py(Math.min(distance(r), high));
      const bar = svg('rect', {x: x + slot * 0.15, width: Math.max(1, slot * 0.7),
                               y, height: Math.max(0.5, H - bottom - y),
                               class: r.outlier ? 'residual outlier' : 'residual'},
                      plot);
      if (cut && residuals.length <= 100) {
        // Neighbours' labels take turns in height, so that they do not
        // overlap.
        const previousCut = i > 0 && distance(residuals[i - 1]) > high;
        stagger = previousCut ? !stagger : false;
        svg('text', {x: x + slot / 2, y: stagger ? top - 11 : top - 2,
                     class: 'cut-label', 'text-anchor': 'middle'}, plot,
            mm(distance(r), 1));
      }
      svg('title', {}, bar, `pose ${r.index}${r.id ? ` (${r.id})` : ''}, ` +
          `group ${r.group}: ${mm(r.distance_mm, 4)} mm` +
          `${r.outlier ? ', outlier' : ''}`);
      if (i % every === 0) {
        svg('text', {x: x + slot / 2, y: H - 12, class: 'tick',
                     'text-anchor': 'middle'}, plot, String(r.index));
      }
    });
    if (record.rms_residual_mm) {
      const y = py(record.rms_residual_mm);
      svg('line', {x1: left, x2: W - right, y1: y, y2: y, class: 'rms'}, plot);
      svg('text', {x: left + 4, y: y - 4, class: 'rms-label',
                   'text-anchor': 'start'}, plot,
          `RMS of the inliers ${mm(record.rms_residual_mm)} mm`);
    }
    svg('text', {x: (left + W - right) / 2, y: H - 1, class: 'axis-name',
                 'text-anchor': 'middle'}, plot, 'pose');
    container.appendChild(plot);
    const count = residuals.filter((r) => r.outlier).length;
    const note = document.createElement('p');
    note.className = 'hint';
    note.textContent = `Revision ${record.revision}: ${residuals.length} poses, ` +
        `${count} outlier${count === 1 ? '' : 's'} (red, left out of the fit)` +
        `${largest > high ? '; bars over the axis are cut, their miss in mm ' +
            'above them' : ''}.`;
    container.appendChild(note);
  }

  // ---- Tables of the tool view ----------------------------------------------

  function drawDriftTable(table, records) {
    const rows = records.filter((r) => r.kind !== 'RECORD_KIND_DELETION' &&
        (r.drift || {}).has_previous);
    if (rows.length === 0) {
      table.innerHTML = '<tbody><tr class="empty"><td>One calibration so far: ' +
          'no drift yet.</td></tr></tbody>';
      return;
    }
    table.innerHTML = '<thead><tr><th scope="col" class="num">Rev</th>' +
        '<th scope="col" class="num">from</th>' +
        '<th scope="col" class="num">Δx mm</th><th scope="col" class="num">Δy mm</th>' +
        '<th scope="col" class="num">Δz mm</th><th scope="col" class="num">|Δ| mm</th>' +
        '<th scope="col" class="num">σ</th><th scope="col" class="num">limit</th>' +
        '<th scope="col">over</th></tr></thead><tbody>' +
        rows.slice().reverse().map((r) => {
          const d = r.drift;
          const delta = d.delta_mm || {};
          return `<tr class="${d.exceeds_limit ? 'over' : ''}">` +
              `<td class="num">${esc(r.revision)}</td>` +
              `<td class="num">${esc(d.previous_revision)}</td>` +
              `<td class="num">${mm(delta.x || 0)}</td>` +
              `<td class="num">${mm(delta.y || 0)}</td>` +
              `<td class="num">${mm(delta.z || 0)}</td>` +
              `<td class="num">${mm(d.distance_mm)}</td>` +
              `<td class="num">${mm(d.sigmas, 1)}</td>` +
              `<td class="num">${mm(d.limit_mm, 2)} mm / ${mm(d.limit_sigmas, 1)} σ</td>` +
              `<td>${d.exceeds_limit ? '<span class="badge drift">over limit</span>' :
                  ''}</td></tr>`;
        }).join('') + '</tbody>';
  }

  function drawRevisions(table, records) {
    table.innerHTML = '<thead><tr><th scope="col" class="num">Rev</th>' +
        '<th scope="col">Kind</th><th scope="col">Saved</th>' +
        '<th scope="col" class="num">TCP x, y, z mm</th>' +
        '<th scope="col" class="num">RMS mm</th><th scope="col" class="num">Poses</th>' +
        '<th scope="col">Note</th><th scope="col">Saved by</th>' +
        '<th scope="col">Request id</th><th scope="col">Source</th></tr></thead><tbody>' +
        records.slice().reverse().map((r) => {
          const deletion = r.kind === 'RECORD_KIND_DELETION';
          const tcp = r.tcp || {};
          return `<tr class="${deletion ? 'deleted' : ''}" data-revision="${esc(r.revision)}">` +
              `<td class="num">${esc(r.revision)}</td>` +
              `<td>${deletion ? '<span class="badge deletion">deleted</span>' :
                  esc(kindName(r.kind))}</td>` +
              `<td title="${esc(new Date(savedAt(r)).toISOString())}">` +
              `${esc(localTime(savedAt(r)))}</td>` +
              `<td class="num">${deletion ? '—' :
                  `${mm(tcp.x)}, ${mm(tcp.y)}, ${mm(tcp.z)}`}</td>` +
              `<td class="num">${deletion ? '—' : mm(r.rms_residual_mm)}</td>` +
              `<td class="num">${deletion ? '—' : esc(r.pose_count || 0)}</td>` +
              `<td>${esc(r.note || '')}</td>` +
              `<td>${r.saved_by ? esc(r.saved_by) : '<span class="ago">—</span>'}</td>` +
              `<td><code>${esc(r.request_id || '')}</code></td>` +
              `<td>${esc(r.source || '')}</td></tr>`;
        }).join('') + '</tbody>';
  }

  // ---- Start ------------------------------------------------------------------

  setUpTokenForm();
  window.addEventListener('hashchange', navigate);
  // Back in view after a while in the background: fetch at once.
  document.addEventListener('visibilitychange', () => {
    if (!document.hidden) refresh();
  });
  navigate();
})();

#include "reports/dashboard_page.h"

#include <fmt/format.h>

#include "reports/html_report.h"
#include "reports/report_page.h"

namespace autogyro::reports {
namespace {

const char* const kLiveStyle = R"css(
.bar { display: flex; width: 16rem; height: 0.9rem; border-radius: 3px; overflow: hidden; background: #e6e9ed; }
.bar span { display: block; height: 100%; }
.bar .done { background: #2e7d32; } .bar .failed { background: #c62828; } .bar .running { background: #1f77b4; }
.counts { font-size: 0.78rem; color: #4a5562; white-space: nowrap; }
.state-active { color: #1f5f99; font-weight: 600; } .state-done { color: #1b7a35; } .state-cancelled { color: #8c564b; }
.dead { color: #b3261e; font-weight: 600; } .alive { color: #1b7a35; }
.live-note { font-size: 0.82rem; color: #5d6773; }
#chart svg { width: 100%; height: auto; border: 1px solid #e3e6ea; border-radius: 6px; background: #fff; margin-bottom: 0.6rem; }
td.reasons { max-width: 26rem; white-space: normal; font-size: 0.78rem; }
form.compare select { min-width: 12rem; }
)css";

// The frame of every page of the service: head, header, navigation, a main with the given
// sections; a live page (a non-empty page_kind) adds its subtitle, footer and script.
std::string frame(const std::string& title, const std::string& subtitle, const std::string& body, const std::string& page_kind,
                  const std::string& attributes) {
  const bool live = !page_kind.empty();
  return fmt::format(
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
      "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<title>{0} - autogyro serve</title>\n"
      "<style>{1}{2}</style>\n</head>\n<body{3}>\n<header>\n<h1>{0}</h1>\n{4}</header>\n"
      "<nav><a href=\"/\">Dashboard</a><a href=\"/regression\">Regression history</a><a href=\"/api/jobs\">API: jobs</a>"
      "<a href=\"/api/outputs\">API: outputs registry</a></nav>\n<main>\n{5}</main>\n{6}</body>\n</html>\n",
      html_escape(title), page::style_sheet(), kLiveStyle,
      live ? fmt::format(" data-page=\"{}\"{}", page_kind, attributes) : std::string(),
      live ? "<p>" + html_escape(subtitle) + "</p>\n" : std::string(), body,
      live ? "<footer>autogyro serve: this page polls the JSON API (docs/api.md) and updates in place.</footer>\n"
             "<script src=\"/static/live.js\"></script>\n"
           : std::string());
}

const char* const kScript = R"js(
'use strict';
(function () {
  const page = document.body.dataset.page;
  const text = (value) => (value === null || value === undefined ? '\u2013' : String(value));
  const el = (tag, content, cls) => {
    const node = document.createElement(tag);
    if (content !== undefined && content !== null) node.textContent = content;
    if (cls) node.className = cls;
    return node;
  };
  const link = (href, content) => { const a = el('a', content); a.href = href; return a; };
  const fixed = (value, digits) => (value === null || value === undefined || !isFinite(value) ? '\u2013' : Number(value).toPrecision(digits));
  const duration = (s) => {
    if (s === null || s === undefined || !isFinite(s)) return '\u2013';
    s = Math.round(s);
    const h = Math.floor(s / 3600), m = Math.floor((s % 3600) / 60), r = s % 60;
    return h > 0 ? `${h} h ${m} min` : m > 0 ? `${m} min ${r} s` : `${r} s`;
  };
  const status = document.getElementById('live-status');
  let polls = 0;
  const said = (message, failed) => {
    status.textContent = message;
    status.className = failed ? 'live-note fail' : 'live-note';
  };

  function bar(job) {
    const total = Math.max(job.runs, 1);
    const wrap = el('div', null, 'bar');
    for (const part of ['done', 'failed', 'running']) {
      const span = el('span', null, part);
      span.style.width = (100 * job[part] / total) + '%';
      span.title = `${job[part]} ${part}`;
      wrap.appendChild(span);
    }
    return wrap;
  }

  function job_row(job) {
    const row = el('tr');
    row.dataset.job = job.id;
    const page_href = job.kind === 'campaign' ? `/campaigns/${job.id}` : `/jobs/${job.id}`;
    const id_cell = el('td'); id_cell.appendChild(link(page_href, String(job.id))); row.appendChild(id_cell);
    row.appendChild(el('td', job.name, 'text'));
    row.appendChild(el('td', job.kind, 'text'));
    row.appendChild(el('td', job.status, 'text state-' + job.status));
    const progress = el('td', null, 'text');
    if (job.campaign) {
      const c = job.campaign;
      progress.appendChild(bar({runs: Math.max(c.budget, c.evaluations), done: c.evaluations, failed: 0, running: 0}));
      progress.appendChild(el('div', `${c.evaluations} of ${c.budget || '?'} evaluations, ${c.feasible} feasible`, 'counts progress-counts'));
    } else {
      progress.appendChild(bar(job));
      progress.appendChild(el('div', `${job.done} done, ${job.failed} failed, ${job.running} running, ${job.pending} pending of ${job.runs}`, 'counts progress-counts'));
    }
    row.appendChild(progress);
    if (job.campaign) {
      const c = job.campaign;
      let best = c.best_objective === null ? 'no feasible point yet' : `best ${fixed(c.best_objective, 5)} (evaluation ${c.best_index})`;
      const met = c.best_constraints.filter((k) => k.met).length;
      if (c.best_constraints.length) best += `; constraints met ${met} of ${c.best_constraints.length}`;
      row.appendChild(el('td', best, 'text'));
    } else {
      const rate = job.runs_per_hour === null ? '\u2013' : `${fixed(job.runs_per_hour, 3)} runs/h`;
      const sim = job.simulated_s_per_wall_s === null ? '' : `, ${fixed(job.simulated_s_per_wall_s, 3)} sim s per s`;
      row.appendChild(el('td', rate + sim, 'text'));
    }
    row.appendChild(el('td', job.eta_s === null ? (job.eta_note || '\u2013') : duration(job.eta_s), 'text'));
    const reasons = el('td', null, 'text reasons');
    for (const r of (job.failure_kinds || job.failure_reasons || []).slice(0, 3)) reasons.appendChild(el('div', `${r.count} \u00d7 ${r.reason}`));
    row.appendChild(reasons);
    const workers = el('td', null, 'text');
    const owners = {};
    for (const lease of job.running_runs || []) {
      const key = lease.owner;
      owners[key] = owners[key] || {state: lease.owner_state, runs: 0};
      owners[key].runs += 1;
    }
    for (const [owner, info] of Object.entries(owners)) {
      const dead = info.state === 'gone' || info.state === 'dead';
      workers.appendChild(el('div', `${owner}: ${info.runs} run${info.runs === 1 ? '' : 's'}, ${dead ? 'DEAD' : info.state}`, dead ? 'dead' : 'alive'));
    }
    if (!Object.keys(owners).length) workers.textContent = '\u2013';
    row.appendChild(workers);
    return row;
  }

  function fill_compare(jobs) {
    for (const name of ['a', 'b']) {
      const select = document.getElementById('compare-' + name);
      const chosen = select.value;
      select.replaceChildren();
      for (const job of jobs.filter((j) => j.kind !== 'campaign')) {
        const option = el('option', `${job.id}: ${job.name}`);
        option.value = job.id;
        select.appendChild(option);
      }
      if (chosen) select.value = chosen;
    }
  }

  let cursor = '';
  async function poll_dashboard() {
    try {
      const response = await fetch('/api/dashboard?after=' + encodeURIComponent(cursor), {cache: 'no-store'});
      if (!response.ok) throw new Error(`HTTP ${response.status}`);
      const data = await response.json();
      polls += 1;
      if (data.changed) {
        cursor = data.cursor;
        const body = document.getElementById('jobs-body');
        body.replaceChildren(...data.jobs.map(job_row));
        document.getElementById('job-count').textContent = String(data.jobs.length);
        const active = data.jobs.filter((j) => j.status === 'active');
        const failed = data.jobs.reduce((n, j) => n + (j.failed || 0), 0);
        const runs = data.jobs.reduce((n, j) => n + (j.campaign ? 0 : j.runs), 0);
        const dead = data.jobs.reduce((n, j) => n + (j.running_runs || []).filter((l) => l.owner_state === 'dead').length, 0);
        const working = data.jobs.reduce((n, j) => n + (j.running || 0), 0);
        const etas = active.map((j) => j.eta_s).filter((e) => e !== null);
        let headline = `${data.jobs.length} job${data.jobs.length === 1 ? '' : 's'}: ${active.length} active, ` +
          `${data.jobs.length - active.length} finished or cancelled; ${failed} failed run${failed === 1 ? '' : 's'} of ${runs}; ` +
          `${working} run${working === 1 ? '' : 's'} in flight`;
        if (etas.length) headline += `; the last active job ends in about ${duration(Math.max(...etas))}`;
        if (dead) headline += `; ${dead} run${dead === 1 ? '' : 's'} held by DEAD workers`;
        const summary = document.getElementById('summary');
        summary.className = 'verdict-block ' + (dead || failed ? 'warn' : active.length ? 'info' : 'pass');
        document.getElementById('summary-headline').textContent = headline;
        fill_compare(data.jobs);
      }
      said(`updated ${data.now_utc} (poll ${polls}; every 2 s)`, false);
    } catch (error) {
      said('cannot reach the server: ' + error.message + '; retrying', true);
    }
    setTimeout(poll_dashboard, 2000);
  }

  // ---- a campaign's live page ----
  const evaluations = [];
  // One panel: `value(e)` per evaluation, green where feasible and red where not; `limit(e)` (a
  // constraint's applied limit) dashed; `best` draws the best feasible value so far.
  function panel(title, value, limit, best) {
    const svg_ns = 'http://www.w3.org/2000/svg';
    const width = 900, height = 300, left = 80, right = 20, top = 48, bottom = 40;
    const svg = document.createElementNS(svg_ns, 'svg');
    svg.setAttribute('viewBox', `0 0 ${width} ${height}`);
    svg.setAttribute('role', 'img');
    svg.setAttribute('aria-label', title);
    const values = [];
    evaluations.forEach((e) => {
      const v = value(e);
      if (v !== null && isFinite(v)) values.push(v);
      const l = limit ? limit(e) : null;
      if (l !== null && isFinite(l)) values.push(l);
    });
    if (!values.length) return null;
    let lo = Math.min(...values), hi = Math.max(...values);
    if (hi === lo) { hi += 1; lo -= 1; }
    const pad = 0.05 * (hi - lo);
    lo -= pad; hi += pad;
    const n = Math.max(evaluations.length, 2);
    const x = (i) => left + (width - left - right) * i / (n - 1);
    const y = (v) => top + (height - top - bottom) * (hi - v) / (hi - lo);
    const add = (tag, attributes, content) => {
      const node = document.createElementNS(svg_ns, tag);
      for (const [k, v] of Object.entries(attributes)) node.setAttribute(k, v);
      if (content !== undefined) node.textContent = content;
      svg.appendChild(node);
      return node;
    };
    add('text', {x: 4, y: 16, 'font-size': 13, 'font-weight': 600}, title);
    add('line', {x1: left, y1: height - bottom, x2: width - right, y2: height - bottom, stroke: '#444'});
    add('line', {x1: left, y1: top, x2: left, y2: height - bottom, stroke: '#444'});
    add('text', {x: left, y: height - 8, 'font-size': 12}, 'evaluation');
    for (const v of [lo + pad, (lo + hi) / 2, hi - pad]) add('text', {x: 4, y: y(v) + 4, 'font-size': 11}, fixed(v, 4));
    if (limit) {
      let path = '';
      evaluations.forEach((e, i) => {
        const l = limit(e);
        if (l !== null && isFinite(l)) path += `${path ? 'L' : 'M'}${x(i)},${y(l)}`;
      });
      if (path) add('path', {d: path, fill: 'none', stroke: '#b3261e', 'stroke-width': 2, 'stroke-dasharray': '6 4', 'class': 'limit'});
    }
    let so_far = null, path = '';
    evaluations.forEach((e, i) => {
      const v = value(e);
      if (v === null || !isFinite(v)) return;
      const ok = e.feasible && e.status !== 'invalid';
      add('circle', {cx: x(i), cy: y(v), r: 3.5, fill: ok ? '#2e7d32' : '#c62828', 'class': ok ? 'feasible' : 'infeasible'})
        .appendChild(document.createElementNS(svg_ns, 'title')).textContent = `evaluation ${e.evaluation_index}: ${v}${ok ? '' : ' (infeasible)'}`;
      if (best && ok && (so_far === null || v < so_far)) so_far = v;
      if (so_far !== null) path += `${path ? 'L' : 'M'}${x(i)},${y(so_far)}`;
    });
    if (path) add('path', {d: path, fill: 'none', stroke: '#1f77b4', 'stroke-width': 2, 'class': 'best-so-far'});
    const legend = [['green: feasible', '#2e7d32'], ['red: infeasible', '#c62828']];
    if (best) legend.push(['line: best feasible so far', '#1f77b4']);
    if (limit) legend.push(['dashed: the limit applied (in sample: less its margin)', '#b3261e']);
    let at = left;  // the legend in one line above the plot, clear of the points
    for (const [label, colour] of legend) {
      add('text', {x: at, y: 34, 'font-size': 11, fill: colour}, label);
      at += 7 * label.length + 18;
    }
    return svg;
  }

  function draw_chart() {
    const chart = document.getElementById('chart');
    const panels = [];
    const objective = panel('objective (lower is better)', (e) => e.objective, null, true);
    if (objective) panels.push(objective);
    const names = [];
    for (const e of evaluations) for (const k of e.constraints) if (!names.includes(k.name)) names.push(k.name);
    for (const name of names) {
      const find = (e) => e.constraints.find((k) => k.name === name);
      const svg = panel(`constraint ${name} (at most its limit)`, (e) => (find(e) ? find(e).value : null),
                        (e) => (find(e) ? find(e).applied_limit : null), false);
      if (svg) panels.push(svg);
    }
    if (!panels.length) { chart.replaceChildren(el('p', 'no evaluation stored yet', 'note')); return; }
    chart.replaceChildren(...panels);
  }

  function evaluation_rows() {
    const body = document.getElementById('evaluations-body');
    body.replaceChildren(...evaluations.slice(-25).reverse().map((e) => {
      const row = el('tr');
      row.appendChild(el('td', String(e.evaluation_index)));
      row.appendChild(el('td', String(e.stage)));
      row.appendChild(el('td', fixed(e.objective, 6)));
      row.appendChild(el('td', e.feasible ? 'yes' : 'no', e.feasible ? 'text alive' : 'text dead'));
      row.appendChild(el('td', Object.entries(e.gains).map(([k, v]) => `${k} = ${fixed(v, 5)}`).join(', '), 'text'));
      row.appendChild(el('td', e.constraints.map((k) => `${k.name} ${fixed(k.value, 5)} / ${fixed(k.applied_limit, 5)} ${k.met ? 'met' : 'NOT met'}`).join('; '), 'text'));
      return row;
    }));
  }

  async function poll_campaign() {
    const id = document.body.dataset.job;
    try {
      const job = await (await fetch(`/api/jobs/${id}`, {cache: 'no-store'})).json();
      if (job.error) throw new Error(job.error);
      document.getElementById('campaign-name').textContent = job.name;
      const c = job.campaign || {evaluations: 0, budget: 0, feasible: 0, best_objective: null, best_constraints: []};
      document.getElementById('campaign-progress').textContent =
        `${c.evaluations} of ${c.budget || '?'} evaluations (${c.feasible} feasible); status ${job.status}; ETA ${duration(c.eta_s)}`;
      document.getElementById('campaign-best').textContent = c.best_objective === null
        ? 'no feasible evaluation yet'
        : [`best feasible so far: ${c.objective} = ${fixed(c.best_objective, 6)} at evaluation ${c.best_index}`,
           ...c.best_constraints.map((k) => `${k.name} ${fixed(k.value, 5)} (limit ${fixed(k.limit, 5)}, ${k.met ? 'met' : 'NOT met'})`)].join('; ');
      for (;;) {
        const page = await (await fetch(`/api/jobs/${id}/evaluations?offset=${evaluations.length}&limit=500`, {cache: 'no-store'})).json();
        evaluations.push(...page.evaluations);
        if (!page.evaluations.length || page.next_offset === null) break;
      }
      polls += 1;
      draw_chart();
      evaluation_rows();
      said(`updated ${new Date().toISOString()} (poll ${polls}; every 2 s)`, false);
    } catch (error) {
      said('cannot reach the server: ' + error.message + '; retrying', true);
    }
    setTimeout(poll_campaign, 2000);
  }

  if (page === 'dashboard') {
    document.getElementById('compare-form').addEventListener('submit', (event) => {
      event.preventDefault();
      const a = document.getElementById('compare-a').value, b = document.getElementById('compare-b').value;
      window.location.href = `/compare?a=${encodeURIComponent(a)}&b=${encodeURIComponent(b)}`;
    });
    poll_dashboard();
  } else if (page === 'campaign') {
    poll_campaign();
  }
})();
)js";

}  // namespace

std::string dashboard_html(const std::string& title) {
  const std::string body =
      "<section id=\"summary\" class=\"verdict-block info\">\n<h2>Now</h2>\n<p class=\"headline\" id=\"summary-headline\">"
      "loading ...</p>\n</section>\n"
      "<section id=\"jobs\">\n<h2>Jobs and campaigns (<span id=\"job-count\">0</span>)</h2>\n"
      "<p id=\"live-status\" class=\"live-note\">loading ...</p>\n"
      "<div class=\"table-wrap\"><table id=\"jobs-table\">\n<thead><tr><th>id</th><th class=\"text\">name</th>"
      "<th class=\"text\">kind</th><th class=\"text\">status</th><th class=\"text\">progress</th>"
      "<th class=\"text\">throughput / best</th><th class=\"text\">ETA</th><th class=\"text\">failure reasons</th>"
      "<th class=\"text\">workers</th></tr></thead>\n<tbody id=\"jobs-body\"></tbody></table></div>\n"
      "<p class=\"note\">A job's id opens its page (built from the database when asked, the same page "
      "<code>autogyro report</code> writes); a campaign's opens its live page.</p>\n</section>\n"
      "<section id=\"compare\">\n<h2>Compare two jobs flown over the same design</h2>\n"
      "<form id=\"compare-form\" class=\"compare\"><label>A <select id=\"compare-a\"></select></label> "
      "<label>B <select id=\"compare-b\"></select></label> <button type=\"submit\">Compare</button></form>\n</section>\n";
  return frame(title, "Jobs, campaigns and their progress, live", body, "dashboard", "");
}

std::string campaign_live_html(std::int64_t job_id) {
  const std::string body = fmt::format(
      "<section id=\"verdict\" class=\"verdict-block\">\n<h2>Where the optimiser is: <span id=\"campaign-name\"></span></h2>\n"
      "<p class=\"headline\" id=\"campaign-best\">loading ...</p>\n<p id=\"campaign-progress\"></p>\n"
      "<p id=\"live-status\" class=\"live-note\"></p>\n</section>\n"
      "<section id=\"objective\">\n<h2>Objective and constraints per evaluation</h2>\n<div id=\"chart\"></div>\n"
      "<p class=\"note\">Green: feasible evaluations; red: infeasible ones; the line: the best feasible objective so far; "
      "dashed: each constraint's limit as applied (in the training stages less its in-sample margin). "
      "The full campaign page (in- and out-of-sample figures, the best gains against the reference): "
      "<a href=\"/campaigns/{0}/report\">/campaigns/{0}/report</a>.</p>\n</section>\n"
      "<section id=\"evaluations\">\n<h2>The last 25 evaluations</h2>\n<div class=\"table-wrap\"><table>\n"
      "<thead><tr><th>evaluation</th><th>stage</th><th>objective</th><th class=\"text\">feasible</th>"
      "<th class=\"text\">gains</th><th class=\"text\">constraints</th></tr></thead>\n<tbody id=\"evaluations-body\"></tbody>"
      "</table></div>\n</section>\n",
      job_id);
  return frame(fmt::format("Campaign {}", job_id), "a tuning campaign, live", body, "campaign",
               fmt::format(" data-job=\"{}\"", job_id));
}

std::string service_page_html(const std::string& title, const std::string& body) { return frame(title, "", body, "", ""); }

const std::string& live_script() {
  static const std::string script = kScript;
  return script;
}

}  // namespace autogyro::reports

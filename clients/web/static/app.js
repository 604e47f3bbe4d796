// rivetweb's pages: one shell (index.html) filled from the JSON API (/api/v1/), by the page's
// path; the filters are the URL's query, so every view's URL can be sent to a colleague. Plain
// browser JavaScript, nothing fetched from elsewhere. Every text from the API goes into the page
// as text (never as HTML). Test hooks are data-* attributes as in the part report.
'use strict';

const SVG_NS = 'http://www.w3.org/2000/svg';
const query = new URLSearchParams(window.location.search);
const FILTERS = ['program', 'serial', 'part', 'rivet', 'device', 'station', 'from', 'to', 'colour'];

// An element with attributes and children (strings become text nodes).
function h(tag, attributes, ...children) {
  const svg = ['svg', 'circle', 'rect', 'line', 'text', 'g', 'polyline', 'title', 'a'].includes(tag) &&
      (tag !== 'a' || (attributes && attributes.svg));
  const element = svg ? document.createElementNS(SVG_NS, tag) : document.createElement(tag);
  for (const [name, value] of Object.entries(attributes || {})) {
    if (name === 'svg' || value === undefined || value === null) continue;
    element.setAttribute(name, String(value));
  }
  for (const child of children.flat()) {
    if (child === undefined || child === null) continue;
    element.append(typeof child === 'string' || typeof child === 'number' ? String(child) : child);
  }
  return element;
}

function number(value, decimals) {
  return typeof value === 'number' && isFinite(value) ? value.toFixed(decimals) : 'n/a';
}

function time(text) {
  return text ? text.replace('T', ' ').replace(/\.\d+Z$/, 'Z') : 'n/a';
}

// A URL of this site with the current filters (those in `keep`) and `extra`.
function link(path, extra, keep) {
  const params = new URLSearchParams();
  for (const name of keep || FILTERS)
    if (query.get(name)) params.set(name, query.get(name));
  for (const [name, value] of Object.entries(extra || {})) {
    if (value === undefined || value === null || value === '')
      params.delete(name);
    else
      params.set(name, value);
  }
  const text = params.toString();
  return path + (text ? '?' + text : '');
}

// The API's answers of the render under way: a poll re-draws the page only when they changed.
let answers = [];

// The API's JSON; an HTTP error becomes an exception with the API's message.
// `record` false: an answer that is no part of the page's signature (filled in after drawing).
async function api(path, params, record = true) {
  const search = new URLSearchParams();
  for (const [name, value] of Object.entries(params || {}))
    if (value) search.set(name, value);
  const text = search.toString();
  const response = await fetch('/api/v1/' + path + (text ? '?' + text : ''), {cache: 'no-store'});
  const bodyText = await response.text();
  if (record) answers.push(bodyText);
  const body = JSON.parse(bodyText);
  if (!response.ok) throw new Error(body.error ? body.error.message : 'HTTP ' + response.status);
  return body;
}

function verdictBadge(verdict) {
  const name = (verdict || 'VERDICT_UNSPECIFIED').replace('VERDICT_', '');
  return h('span', {class: 'verdict verdict-' + name.toLowerCase(), 'data-verdict': name}, name);
}

function showError(error) {
  const box = document.getElementById('error');
  box.textContent = error.message;
  box.hidden = false;
}

function table(id, headings, rows) {
  return h(
      'table', {id}, h('thead', {}, h('tr', {}, headings.map((text) => h('th', {}, text)))),
      h('tbody', {}, rows));
}

function capabilityCell(capability, name) {
  const index = capability ? capability[name] : undefined;
  return h('td', {class: 'number', 'data-field': name}, index ? number(index.value, 2) : 'n/a');
}

// --- the parts ---

// The counts and capability of each part listed, filled in as each part's statistics arrive (a
// part's statistics read all its results: the list itself is drawn first).
async function fillPartCounts() {
  const filters = {
    serial: query.get('serial'),
    device: query.get('device'),
    from: query.get('from'),
    to: query.get('to')
  };
  await Promise.all([...document.querySelectorAll('tr.part')].map(async (row) => {
    const stats =
        await api('statistics', Object.assign({part: row.dataset.part}, filters), false).catch(() => null);
    const cells = {
      pass: stats && stats.current.pass,
      fail: stats && stats.current.fail,
      inconclusive: stats && stats.current.inconclusive,
      degraded: stats && stats.degradedRivets
    };
    for (const [name, value] of Object.entries(cells)) {
      row.querySelector(`td[data-field=${name}]`).textContent = stats ? String(value) : 'n/a';
    }
    for (const name of ['ppk', 'cpk']) {
      row.querySelector(`td[data-field=${name}]`)
          .replaceWith(capabilityCell(stats && stats.capability, name));
    }
    row.dataset.counts = stats ? 'filled' : 'unavailable';
  }));
  markOnce('rivetweb-filled');
}

// A performance mark at the first time the page gets there (web_bench reads them: the time from
// the navigation's start to the data drawn, and on the parts page to every count filled).
function markOnce(name) {
  if (performance.getEntriesByName(name).length === 0) performance.mark(name);
}

async function partsPage() {
  const listing = await api('parts');
  const wanted = query.get('part');
  const parts = listing.parts.filter((part) => !wanted || part.partNumber === wanted);
  const pending = (name) => h('td', {class: 'number', 'data-field': name}, '\u2026');
  const rows = parts.map(
      (part) =>
          h('tr', {class: 'part', 'data-part': part.partNumber, 'data-counts': 'pending'},
            h('td', {},
              h('a', {href: link('/part', {part: part.partNumber}), class: 'part-link'}, part.partNumber)),
            h('td', {class: 'number'}, part.aircraftCount), h('td', {class: 'number'}, part.rivetCount),
            h('td', {class: 'number'}, part.measurementCount), pending('pass'), pending('fail'),
            pending('inconclusive'), pending('degraded'), pending('ppk'), pending('cpk'),
            h('td', {}, time(part.lastMeasuredAt))));
  afterDraw = fillPartCounts;
  return [
    h('h2', {}, 'Parts'),
    parts.length ? table(
                       'parts',
                       [
                         'Part', 'Aircraft', 'Rivets', 'Measurements', 'Pass', 'Fail', 'Inconcl.', 'Degraded',
                         'Ppk', 'Cpk', 'Last measured'
                       ],
                       rows) :
                   h('p', {class: 'empty'},
                     'No part has stored measurements' + (wanted ? ' with part number ' + wanted : '') + '.')
  ];
}

// --- one part: summary, map, rivets ---

const VERDICT_COLOURS = {
  PASS: '#1b7f3b',
  FAIL: '#c62828',
  INCONCLUSIVE: '#f2b705',
  VERDICT_UNSPECIFIED: '#9e9e9e'
};

// Blue (sunk) - white (flush) - red (proud), saturated at the tolerance.
function heightColour(height, tolerance) {
  const t = Math.max(-1, Math.min(1, height / (tolerance || 100)));
  const fade = (from) => Math.round(255 + (from - 255) * Math.abs(t));
  return t >= 0 ? `rgb(255,${fade(40)},${fade(40)})` : `rgb(${fade(30)},${fade(90)},255)`;
}

function partMap(statistics, rivets) {
  const placed = rivets.filter((rivet) => rivet.partXMm !== undefined && rivet.partYMm !== undefined);
  if (!placed.length)
    return h('p', {class: 'note', id: 'no-map'}, 'No rivet carries a position on the part.');
  const xs = placed.map((r) => r.partXMm), ys = placed.map((r) => r.partYMm);
  const [x0, x1, y0, y1] = [Math.min(...xs), Math.max(...xs), Math.min(...ys), Math.max(...ys)];
  const width = 760, height = 380, margin = 40;
  const sx = (x) =>
      margin + (x1 === x0 ? (width - 2 * margin) / 2 : (x - x0) * (width - 2 * margin) / (x1 - x0));
  const sy = (y) => height - margin -
      (y1 === y0 ? (height - 2 * margin) / 2 : (y - y0) * (height - 2 * margin) / (y1 - y0));
  const byHeight = query.get('colour') === 'height';
  const svg =
      h('svg', {
        id: 'part-map',
        viewBox: `0 0 ${width} ${height}`,
        role: 'img',
        'aria-label': 'rivets on the part',
        'data-colour': byHeight ? 'height' : 'verdict'
      },
        h('rect', {class: 'part-outline', x: 10, y: 10, width: width - 20, height: height - 20}));
  for (const rivet of placed) {
    const fill = byHeight ? heightColour(rivet.hasHeight ? rivet.meanHeightUm : 0, statistics.toleranceUm) :
                            VERDICT_COLOURS[rivet.verdict];
    const marker =
        h('circle', {
          class: 'marker',
          cx: sx(rivet.partXMm).toFixed(1),
          cy: sy(rivet.partYMm).toFixed(1),
          r: 9,
          fill,
          'data-rivet-id': rivet.rivetId,
          'data-serial': rivet.aircraftSerial,
          'data-status': rivet.verdict,
          'data-height-um': rivet.meanHeightUm
        },
          h('title', {},
            `${rivet.aircraftSerial} ${rivet.rivetId}: ${rivet.verdict}, ` +
                `${number(rivet.meanHeightUm, 1)} um`));
    const target =
        link('/rivet', {part: statistics.partNumber, serial: rivet.aircraftSerial, rivet: rivet.rivetId});
    svg.append(
        h('a', {svg: true, href: target, class: 'marker-link'}, marker,
          h('text', {
            class: 'marker-label',
            x: sx(rivet.partXMm).toFixed(1),
            y: (sy(rivet.partYMm) - 13).toFixed(1),
            'text-anchor': 'middle'
          },
            rivet.rivetId)));
  }
  return svg;
}

function summary(statistics) {
  const field = (name, value) => h('td', {'data-field': name}, value);
  const capability = statistics.capability || {};
  return h(
      'table', {id: 'summary'},
      h('tbody', {},
        h('tr', {}, h('th', {}, 'Rivets measured'), field('rivets_measured', statistics.rivetsMeasured),
          h('th', {}, 'Measurements'),
          field(
              'measurements',
              statistics.allMeasurements.pass + statistics.allMeasurements.fail +
                  statistics.allMeasurements.inconclusive)),
        h('tr', {}, h('th', {}, 'Pass'), field('pass', statistics.current.pass), h('th', {}, 'Fail'),
          field('fail', statistics.current.fail)),
        h('tr', {}, h('th', {}, 'Inconclusive'), field('inconclusive', statistics.current.inconclusive),
          h('th', {}, 'Degraded'), field('degraded', statistics.degradedRivets)),
        h('tr', {}, h('th', {}, 'Mean height (um)'),
          field('mean_um', number(statistics.meanHeight.meanUm, 1)), h('th', {}, 'Tolerance (um)'),
          field('tolerance_um', '\u00b1' + number(statistics.toleranceUm, 1))),
        h('tr', {}, h('th', {}, 'Pp / Ppk'),
          field(
              'ppk',
              (capability.pp ? number(capability.pp.value, 2) : 'n/a') + ' / ' +
                  (capability.ppk ? number(capability.ppk.value, 2) : 'n/a')),
          h('th', {}, 'Cp / Cpk'),
          field(
              'cpk',
              (capability.cp ? number(capability.cp.value, 2) : 'n/a') + ' / ' +
                  (capability.cpk ? number(capability.cpk.value, 2) : 'n/a'))),
        capability.note ? h('tr', {}, h('td', {colspan: 4, class: 'note'}, capability.note)) : null));
}

// The current results that match programme and station (not filters of the statistics): the
// part's history under those filters, by result id.
async function matchingResults(part) {
  if (!query.get('program') && !query.get('station')) return null;
  const listing = await api('measurements', {
    part,
    program: query.get('program'),
    station: query.get('station'),
    serial: query.get('serial'),
    device: query.get('device'),
    from: query.get('from'),
    to: query.get('to'),
    page_size: 1000
  });
  return new Set(listing.records.map((record) => record.resultId));
}

async function partPage() {
  const part = query.get('part');
  if (!part) throw new Error('Choose a part: /part?part=PART (the parts page links each).');
  const statistics = await api('statistics', {
    part,
    serial: query.get('serial'),
    device: query.get('device'),
    from: query.get('from'),
    to: query.get('to')
  });
  const keep = await matchingResults(part);
  const rivets = statistics.rivets.filter(
      (rivet) => (!keep || keep.has(rivet.resultId)) &&
          (!query.get('rivet') || rivet.rivetId === query.get('rivet')));
  const rows = rivets.map(
      (rivet) =>
          h('tr', {
            class: 'rivet',
            'data-rivet-id': rivet.rivetId,
            'data-serial': rivet.aircraftSerial,
            'data-verdict': rivet.verdict
          },
            h('td', {}, rivet.aircraftSerial),
            h('td', {},
              h('a', {
                class: 'rivet-link',
                href: link('/rivet', {part, serial: rivet.aircraftSerial, rivet: rivet.rivetId})
              },
                rivet.rivetId)),
            h('td', {}, verdictBadge(rivet.verdict),
              rivet.degraded ? h('span', {class: 'degraded'}, ' degraded') : null),
            h('td', {class: 'number', 'data-field': 'mean_um'},
              rivet.hasHeight ? number(rivet.meanHeightUm, 1) : 'no head'),
            h('td', {class: 'number'}, number(rivet.maxAbsHeightUm, 1)),
            h('td', {}, rivet.deviceId + ' v' + rivet.calibrationVersion),
            h('td', {}, time(rivet.measuredAt))));
  document.getElementById('title').textContent = 'Part ' + part;
  return [
    h('section', {id: 'statistics'}, h('h2', {}, 'Tolerance statistics'), summary(statistics)),
    h('section', {}, h('h2', {}, 'Part map'), partMap(statistics, rivets),
      h('p', {class: 'legend'},
        query.get('colour') === 'height' ?
            'Colour: mean height, blue sunk to red proud, full at the tolerance.' :
            'Colour: verdict (green pass, red fail, yellow inconclusive). Click a rivet for its history.')),
    h('section', {}, h('h2', {}, 'Rivets (current result)'),
      table(
          'rivets',
          ['Serial', 'Rivet', 'Verdict', 'Mean (um)', 'Max |h| (um)', 'Device / calibration', 'Measured'],
          rows))
  ];
}

// --- one rivet's history ---

function heightMap(record) {
  const points = (record.result.points || []).filter((point) => !point.rejected);
  if (!points.length) return h('p', {class: 'note'}, 'no points stored');
  const us = points.map((p) => p.u), vs = points.map((p) => p.v);
  const [u0, u1, v0, v1] = [Math.min(...us), Math.max(...us), Math.min(...vs), Math.max(...vs)];
  const span = Math.max(u1 - u0, v1 - v0, 1), size = 300;
  const svg = h('svg', {
    class: 'height-map',
    viewBox: `0 0 ${size + 20} ${size + 20}`,
    role: 'img',
    'aria-label': 'heights of the points',
    'data-points': points.length
  });
  for (const point of points) {
    svg.append(h('circle', {
      class: 'height-point',
      cx: (10 + (point.u - u0) * size / span).toFixed(1),
      cy: (10 + (point.v - v0) * size / span).toFixed(1),
      r: point.onRivet ? 3 : 2,
      fill: heightColour(point.heightUm, record.result.toleranceUm),
      'data-height-um': point.heightUm,
      'data-on-rivet': point.onRivet
    }));
  }
  return svg;
}

function measurementSection(record) {
  const context = record.context, result = record.result;
  const fact = (label, name, value) => h('tr', {}, h('th', {}, label), h('td', {'data-field': name}, value));
  const overlay = record.imageArchived ?
      h('img', {
        class: 'overlay',
        alt: 'overlay of ' + record.resultId,
        'data-state': 'waiting',
        'data-src': '/api/v1/measurements/' + encodeURIComponent(record.resultId) + '/overlay.png'
      }) :
      h('div', {class: 'thumbnail missing'}, 'no overlay: frame not archived');
  return h(
      'section', {class: 'measurement', 'data-result-id': record.resultId, 'data-verdict': result.verdict},
      h('div', {class: 'facts'}, h('h3', {}, time(record.createdAt), ' ', verdictBadge(result.verdict)),
        h('table', {class: 'facts'},
          h('tbody', {}, fact('Mean height (um)', 'mean_um', number(result.meanHeightUm, 1)),
            fact('Max |height| (um)', 'max_abs_um', number(result.maxAbsHeightUm, 1)),
            fact('Tolerance (um)', 'tolerance_um', '\u00b1' + number(result.toleranceUm, 1)),
            fact('Reason', 'reason', result.reason || '-'),
            fact(
                'Device', 'device',
                h('a', {href: link('/devices', {device: context.deviceId}, [])}, context.deviceId)),
            fact('Calibration version', 'calibration_version', record.calibrationVersion),
            fact(
                'Interim check', 'check',
                record.unverified ? 'measured UNVERIFIED (check failed or overdue)' :
                                    'passed or not required at the time'),
            fact(
                'Programme / station', 'station',
                (context.aircraftProgram || '-') + ' / ' + (context.station || '-')),
            fact('Points', 'points', (result.points || []).length),
            fact(
                'Result id', 'result_id',
                h('a', {href: '/api/v1/measurements/' + record.resultId + '?points=true'},
                  record.resultId))))),
      overlay, heightMap(record));
}

async function rivetPage() {
  const [part, serial, rivet] = [query.get('part'), query.get('serial'), query.get('rivet')];
  if (!part || !rivet)
    throw new Error('Choose a rivet: /rivet?part=PART&serial=SERIAL&rivet=RIVET (a part\'s map links each).');
  const history = await api('measurements', {
    part,
    serial,
    rivet,
    device: query.get('device'),
    program: query.get('program'),
    station: query.get('station'),
    from: query.get('from'),
    to: query.get('to'),
    points: 'true'
  });
  document.getElementById('title').textContent =
      `Rivet ${rivet} of ${serial || 'every serial'}, part ${part}`;
  return [
    h('p', {class: 'meta'},
      h('a', {href: link('/part', {rivet: null, serial: null}), id: 'back-to-part'}, '\u2190 part ' + part),
      ` \u00b7 ${history.records.length} measurement(s), newest first`),
    h('div', {id: 'history'},
      history.records.length ? history.records.map(measurementSection) :
                               h('p', {class: 'empty'}, 'No measurement matches.'))
  ];
}

// --- devices ---

async function devicesPage() {
  const listing = await api('devices');
  const wanted = query.get('device');
  const rows = listing.devices.filter((device) => !wanted || device.deviceId === wanted).map((device) => {
    const status = device.checkStatus;
    const check = !status.checksRequired ? 'not-gated' : status.verified ? 'verified' : 'not-verified';
    return h(
        'tr', {class: 'device', 'data-key': device.deviceId}, h('td', {}, device.deviceId),
        h('td', {},
          device.calibrations.map(
              (c) =>
                  h('span', {class: 'calibration', 'data-version': c.version, 'data-active': c.active},
                    `v${c.version}${c.active ? ' (active)' : ''} ` + time(c.createdAt) + '; '))),
        h('td', {class: 'device-check', 'data-check': check}, check === 'not-gated' ? 'not gated' : check,
          status.problem ? ' \u2014 ' + status.problem : '',
          status.dueAt ? ' (due ' + time(status.dueAt) + ')' : ''),
        h('td', {},
          h('a', {class: 'results-chart', href: link('/chart', {device: device.deviceId}, [])},
            'results chart'),
          ' ',
          h('a', {class: 'checks-chart', href: link('/chart', {device: device.deviceId, checks: 'true'}, [])},
            'checks chart')));
  });
  return [
    h('h2', {}, 'Devices'), table('devices', ['Device', 'Calibrations', 'Interim check', 'Charts'], rows)
  ];
}

// --- control charts ---

// `names`: the labels of the centre line and the upper and lower lines.
function chartSvg(chart, names = ['CL', 'UCL', 'LCL']) {
  const points = chart.points || [];
  const values = points.map((p) => p.valueUm).concat([chart.uclUm, chart.lclUm]);
  const [lo, hi] = [Math.min(...values), Math.max(...values)];
  // Room on the left for the longest label and its value (about 7 px a character).
  const width = 760, height = 300, bottom = 30,
        left = Math.max(60, 7 * Math.max(...names.map((n) => n.length + 6)));
  const sx = (i) =>
      left + (points.length > 1 ? i * (width - left - 20) / (points.length - 1) : (width - left) / 2);
  const sy = (v) => 10 + (hi === lo ? 0.5 : (hi - v) / (hi - lo)) * (height - bottom - 10);
  const svg = h('svg', {class: 'control-chart', viewBox: `0 0 ${width} ${height}`, role: 'img'});
  const limit = (value, name, cls) => {
    svg.append(
        h('line', {
          class: cls,
          x1: left,
          x2: width - 20,
          y1: sy(value).toFixed(1),
          y2: sy(value).toFixed(1),
          'data-limit': name,
          'data-um': value
        }),
        h('text', {class: 'label', x: 4, y: (sy(value) + 4).toFixed(1)}, `${name} ${number(value, 1)}`));
  };
  limit(chart.centreUm, names[0], 'centre-line');
  limit(chart.uclUm, names[1], 'control-limit');
  limit(chart.lclUm, names[2], 'control-limit');
  svg.append(h('polyline', {
    class: 'chart-trace',
    points: points.map((p, i) => `${sx(i).toFixed(1)},${sy(p.valueUm).toFixed(1)}`).join(' ')
  }));
  points.forEach((p, i) => {
    const broken = (p.rules || []).length > 0;
    svg.append(
        h('circle', {
          class: 'chart-point',
          cx: sx(i).toFixed(1),
          cy: sy(p.valueUm).toFixed(1),
          r: 4,
          fill: broken ? '#c62828' : '#3f6ea6',
          'data-result-id': p.resultId,
          'data-rules': (p.rules || []).join(','),
          'data-flagged': broken
        },
          h('title', {},
            `${time(p.measuredAt)} ${number(p.valueUm, 1)} um` +
                (broken ? ' rules ' + p.rules.join(',') : ''))));
    if (broken)
      svg.append(
          h('circle', {class: 'violation-mark', cx: sx(i).toFixed(1), cy: sy(p.valueUm).toFixed(1), r: 8}));
  });
  return svg;
}

async function chartPage() {
  const params = {
    part: query.get('part'),
    rivet: query.get('rivet'),
    device: query.get('device'),
    from: query.get('from'),
    to: query.get('to'),
    checks: query.get('checks')
  };
  if (!params.device && !(params.part && params.rivet)) {
    return [h(
        'p', {class: 'note'},
        'A control chart is of a rivet position (part and rivet) or of a device: ' +
            'fill the filters above, or follow a device\'s link on the Devices page.')];
  }
  const chart = await api('control-chart', params);
  const series =
      params.device && !params.rivet ? 'device ' + params.device : `rivet ${params.rivet} of ${params.part}`;
  document.getElementById('title').textContent =
      'Control chart: ' + series + (params.checks ? ' (interim checks)' : '');
  return [h(
      'figure', {class: 'control-chart', 'data-series': series}, chartSvg(chart),
      h('figcaption', {class: 'note'},
        `${(chart.points || []).length} points; red: a point that breaks a rule.`))];
}

// --- gauge studies ---

function studyForm() {
  const form =
      h('form', {method: 'get', id: 'study-form'},
        h('label', {}, 'Study id ', h('input', {name: 'study', size: 20})),
        h('label', {}, ' Reference (um, a type 1 study) ', h('input', {name: 'reference_um', size: 8})),
        h('label', {}, ' Tolerance width (um) ', h('input', {name: 'tolerance_width_um', size: 8})),
        h('button', {type: 'submit'}, 'Show'));
  // Empty fields stay out of the URL: without a reference it is a type 2 study.
  form.addEventListener('submit', () => {
    for (const input of form.querySelectorAll('input'))
      if (!input.value) input.disabled = true;
  });
  return [
    h('p', {class: 'note'},
      'A type 2 gauge R&R study by its study id; with the reference rivet\'s certified height, ' +
          'a type 1 study (Cg, Cgk) of the readings of that study id:'),
    form
  ];
}

// A type 1 study: the reference rivet measured repeatedly; its readings against the reference
// +- K/200 T (the band Cg is judged by), and the figures.
async function type1StudyPage(study) {
  const result = await api('type1-study', {
    study,
    reference_um: query.get('reference_um'),
    tolerance_width_um: query.get('tolerance_width_um'),
    resolution_um: query.get('resolution_um')
  });
  document.getElementById('title').textContent = 'Type 1 study ' + study;
  const half = result.percentOfTolerance / 200 * result.toleranceWidthUm;
  const chart = {
    points: (result.readings ||
             []).map((r) => ({valueUm: r.meanHeightUm, resultId: r.resultId, measuredAt: r.measuredAt})),
    centreUm: result.referenceUm,
    uclUm: result.referenceUm + half,
    lclUm: result.referenceUm - half
  };
  const um = (value, decimals) => number(value, decimals) + ' um';
  const figures = [
    ['count', 'Readings', number(result.count, 0)], ['reference', 'Reference', um(result.referenceUm, 3)],
    ['mean', 'Mean', um(result.meanUm, 3)], ['stddev', 'Standard deviation', um(result.stddevUm, 4)],
    [
      'bias', 'Bias',
      `${um(result.biasUm, 3)} (t ${number(result.biasT, 2)}, p ${number(result.biasP, 4)}` +
          (result.biasSignificant ? ', significant)' : ', not significant)')
    ],
    ['tolerance', 'Tolerance width T', um(result.toleranceWidthUm, 1)], ['cg', 'Cg', number(result.cg, 2)],
    ['cgk', 'Cgk', number(result.cgk, 2)],
    ['var-repeatability', '%Var repeatability', number(result.percentVarRepeatability, 1) + ' %'],
    [
      'var-repeatability-bias', '%Var repeatability and bias',
      number(result.percentVarRepeatabilityAndBias, 1) + ' %'
    ]
  ];
  if (result.resolutionUm !== undefined)
    figures.push([
      'resolution', 'Resolution',
      `${um(result.resolutionUm, 3)} = ${number(result.percentResolution, 2)} % of T (` +
          (result.resolutionAdequate ? 'adequate' : 'too coarse') +
          `, at most ${number(result.maxResolutionPercent, 1)} %)`
    ]);
  const rows = figures.map(
      ([key, label, value]) =>
          h('tr', {class: 'type1-row', 'data-figure': key}, h('td', {}, label),
            h('td', {class: 'number'}, value)));
  return [
    h('p', {class: 'type1-verdict meta', 'data-capable': String(result.capable)},
      result.capable ? 'Capable: Cg and Cgk at least 1.33.' : 'Not capable: Cg or Cgk below 1.33.'),
    table('type1', ['Figure', 'Value'], rows),
    h('figure', {class: 'control-chart type1-chart'},
      chartSvg(
          chart,
          [
            'Ref', `+${number(result.percentOfTolerance / 2, 0)}% T`,
            `-${number(result.percentOfTolerance / 2, 0)}% T`
          ]),
      h('figcaption', {class: 'note'},
        `${chart.points.length} readings of the reference in the order measured, against the reference +- ` +
            `${number(result.percentOfTolerance / 2, 0)} % of T.`))
  ];
}

async function studyPage() {
  const study = query.get('study');
  if (!study) return studyForm();
  if (query.get('reference_um')) return type1StudyPage(study);
  const result = await api('gauge-study', {study, tolerance_width_um: query.get('tolerance_width_um')});
  document.getElementById('title').textContent = 'Gauge study ' + study;
  // The table the study's figures come from: with the interaction, or with it pooled.
  const anova = result.interactionPooled ? result.withoutInteraction : result.withInteraction;
  const sources = [
    ['part', 'Part'], ['appraiser', 'Appraiser'], ['interaction', 'Part x appraiser'],
    ['repeatability', 'Repeatability'], ['total', 'Total']
  ];
  const rows = sources.filter(([key]) => anova && anova[key]).map(([key, label]) => {
    const row = anova[key];
    return h(
        'tr', {class: 'anova-row', 'data-source': key}, h('td', {}, label),
        h('td', {class: 'number'}, number(row.df, 0)), h('td', {class: 'number'}, number(row.ssUm2, 3)),
        h('td', {class: 'number'}, number(row.msUm2, 3)), h('td', {class: 'number'}, number(row.f, 3)),
        h('td', {class: 'number'}, number(row.p, 4)));
  });
  return [
    h('p', {class: 'meta'},
      result.interactionPooled ? 'Interaction pooled into the error.' : 'With the interaction.'),
    table('anova', ['Source', 'DF', 'SS (um\u00b2)', 'MS (um\u00b2)', 'F', 'p'], rows),
    h('pre', {id: 'study-json'}, JSON.stringify(result, null, 1).slice(0, 4000))
  ];
}

// --- the frame of every page ---

const PAGES = {
  '/': partsPage,
  '/part': partPage,
  '/rivet': rivetPage,
  '/devices': devicesPage,
  '/chart': chartPage,
  '/study': studyPage
};
const NAV = {
  '/': 'nav-parts',
  '/part': 'nav-parts',
  '/rivet': 'nav-parts',
  '/devices': 'nav-devices',
  '/chart': 'nav-chart',
  '/study': 'nav-study'
};

function fillFilters() {
  const form = document.getElementById('filters');
  form.action = window.location.pathname;
  for (const name of FILTERS)
    if (query.get(name)) form.elements[name].value = query.get(name);
  // Empty fields stay out of the URL, so that it says only what was chosen.
  form.addEventListener('submit', () => {
    for (const name of FILTERS)
      if (!form.elements[name].value) form.elements[name].disabled = true;
  });
}

// Overlays are re-analyses of archived frames (seconds of rivetd's time each): loaded one at a
// time, in page order; one refused for load (429, 503) is tried again, another says why.
async function loadOverlay(image) {
  for (let attempt = 1;; ++attempt) {
    const fresh = image.cloneNode();
    image.replaceWith(fresh);
    image = fresh;
    image.dataset.state = 'loading';
    const loaded = await new Promise((resolve) => {
      image.onload = () => resolve(true);
      image.onerror = () => resolve(false);
      image.src = image.dataset.src;
    });
    if (loaded) {
      image.dataset.state = 'loaded';
      return;
    }
    const response = await fetch(image.dataset.src, {cache: 'no-store'});
    if (response.ok) continue;
    if ((response.status !== 429 && response.status !== 503) || attempt === 5) {
      const body = await response.json().catch(() => ({}));
      image.replaceWith(
          h('div', {class: 'thumbnail missing overlay-error'},
            'no overlay: ' + (body.error ? body.error.message : 'HTTP ' + response.status)));
      return;
    }
    await new Promise((resolve) => window.setTimeout(resolve, 2000 * attempt));
  }
}

async function loadOverlays() {
  for (const image of document.querySelectorAll('img.overlay[data-state=waiting]')) {
    await loadOverlay(image);
  }
}

let shown = null;
// What a page does once drawn (the parts page: its counts).
let afterDraw = null;

async function render() {
  const page = PAGES[window.location.pathname] || partsPage;
  try {
    answers = [];
    afterDraw = null;
    const content = await page();
    // A poll re-draws only when the data changed, so that a reader's place is kept.
    const signature = answers.slice().sort().join('\n');
    if (signature !== shown) {
      shown = signature;
      document.getElementById('view').replaceWith(h('main', {id: 'view'}, content));
      loadOverlays();
      if (afterDraw) afterDraw();
    }
    document.getElementById('error').hidden = true;
    document.getElementById('updated').textContent =
        'updated ' + new Date().toISOString().slice(11, 19) + 'Z';
    document.body.dataset.state = 'ready';
    markOnce('rivetweb-drawn');
  } catch (error) {
    showError(error);
    document.body.dataset.state = 'error';
  }
}

// Whom rivetd takes the browser for, and the role it gives them (GET /api/v1/server): what the
// pages may do is rivetd's to say, not rivetweb's.
async function showIdentity() {
  try {
    const server = await api('server', {}, false);
    const identity = document.getElementById('identity');
    identity.textContent = (server.callerIdentity || 'unknown') + ' \u00b7 ' + (server.callerRole || 'none');
    identity.title = server.callerRoleGrounds || '';
    identity.dataset.role = server.callerRole || 'none';
  } catch (error) {
    document.getElementById('identity').textContent = 'identity unknown: ' + error.message;
  }
}

document.addEventListener('DOMContentLoaded', () => {
  const current = document.getElementById(NAV[window.location.pathname] || 'nav-parts');
  if (current) current.classList.add('current');
  fillFilters();
  showIdentity();
  render();
  const poll = Number(document.body.dataset.pollS);
  if (poll > 0) window.setInterval(render, poll * 1000);
});

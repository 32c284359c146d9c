// CredalMap web page: draws a map from GET /maps/{id}, lists its regions with their credal
// intervals, answers queries, and redraws whenever the map's event stream says it changed.
// Language: the descriptions given, the map's current question, and (with a write token
// typed in, kept in this page only) Yes/No answers and new descriptions.
"use strict";

const PALETTE = ["#4e79a7", "#f28e2b", "#59a14f", "#e15759", "#b07aa1", "#76b7b2",
                 "#edc948", "#ff9da7", "#9c755f", "#bab0ac"];
const SVG_NS = "http://www.w3.org/2000/svg";
const $ = (id) => document.getElementById(id);
const labelColors = new Map();
let events = null;
let question = null;

function colorOf(label) {
  if (label === null || label === undefined) return "#ccc";
  if (!labelColors.has(label)) labelColors.set(label, PALETTE[labelColors.size % PALETTE.length]);
  return labelColors.get(label);
}

function svg(tag, attributes, text) {
  const element = document.createElementNS(SVG_NS, tag);
  for (const [name, value] of Object.entries(attributes)) element.setAttribute(name, value);
  if (text !== undefined) element.textContent = text;
  return element;
}

async function getJSON(url) {
  const response = await fetch(url);
  const body = await response.json();
  if (!response.ok) throw new Error(body.error || response.statusText);
  return body;
}

function drawMap(state) {
  const map = $("map");
  map.replaceChildren();
  const regionLabel = new Map(state.regions.map((r) => [r.id, r.label]));
  if (state.poses.length === 0) {
    map.append(svg("text", { x: 20, y: 30 }, "no observations yet"));
    return;
  }
  const xs = state.poses.map((p) => p.x), ys = state.poses.map((p) => p.y);
  const [minX, maxX, minY, maxY] = [Math.min(...xs), Math.max(...xs), Math.min(...ys), Math.max(...ys)];
  // Room on the right and at the top for the region labels drawn next to the poses.
  const scale = Math.min(470 / Math.max(maxX - minX, 1e-6), 340 / Math.max(maxY - minY, 1e-6));
  const at = (p) => [30 + (p.x - minX) * scale, 380 - (p.y - minY) * scale];
  for (const [a, b] of state.edges) {
    const [x1, y1] = at(state.poses[a]), [x2, y2] = at(state.poses[b]);
    map.append(svg("line", { x1, y1, x2, y2, class: Math.abs(a - b) > 1 ? "loop" : "odometry" }));
  }
  for (const pose of state.poses) {
    const [cx, cy] = at(pose);
    const circle = svg("circle", { cx, cy, r: 6, fill: colorOf(regionLabel.get(pose.region)),
                                   "data-pose": pose.index, "data-region": pose.region });
    circle.append(svg("title", {}, `pose ${pose.index}, region ${pose.region}`));
    map.append(circle);
  }
  for (const region of state.regions) {
    const members = state.poses.filter((p) => p.region === region.id).map(at);
    if (members.length === 0) continue;
    const cx = members.reduce((s, [x]) => s + x, 0) / members.length;
    const cy = members.reduce((s, [, y]) => s + y, 0) / members.length;
    map.append(svg("text", { x: cx + 8, y: cy - 8, class: "region-label",
                             "data-region": region.id }, `${region.id}: ${region.label ?? "?"}`));
  }
}

function drawLegend() {
  $("legend").replaceChildren(...[...labelColors].map(([label, color]) => {
    const item = document.createElement("span");
    const swatch = document.createElement("i");
    swatch.style.background = color;
    item.append(swatch, label);
    return item;
  }));
}

function intervalBar(label, interval, posterior) {
  const row = document.createElement("div");
  row.className = "bar";
  const name = document.createElement("span");
  name.textContent = label;
  const track = document.createElement("span");
  track.className = "track";
  const fill = document.createElement("span");
  fill.className = "interval";
  fill.style.left = `${100 * interval.lower}%`;
  fill.style.width = `${100 * (interval.upper - interval.lower)}%`;
  fill.style.background = colorOf(label);
  track.append(fill);
  if (posterior !== undefined) {
    const mark = document.createElement("span");
    mark.className = "posterior";
    mark.style.left = `${100 * posterior}%`;
    mark.title = `posterior ${posterior.toFixed(3)}`;
    track.append(mark);
  }
  const numbers = document.createElement("span");
  numbers.textContent = `[${interval.lower.toFixed(2)}, ${interval.upper.toFixed(2)}]`;
  row.append(name, track, numbers);
  return row;
}

function drawRegions(state) {
  $("regions").replaceChildren(...state.regions.map((region) => {
    const item = document.createElement("li");
    item.dataset.region = region.id;
    const title = document.createElement("strong");
    title.className = "region-label";
    title.textContent = region.label ?? "?";
    const objects = Object.entries(region.objects).map(([k, v]) => `${k}×${v}`).join(", ");
    item.append(`Region ${region.id}: `, title, ` (${objects || "no objects"})`);
    for (const [label, interval] of Object.entries(region.intervals)) {
      item.append(intervalBar(label, interval, region.labels[label]));
    }
    return item;
  }));
}

async function refresh(mapId) {
  try {
    const state = await getJSON(`/maps/${encodeURIComponent(mapId)}`);
    drawMap(state);
    drawRegions(state);
    drawLegend();
    $("status").textContent = `${state.observations} observations, ${state.regions.length} regions`;
    $("status").dataset.observations = state.observations;
    await refreshLanguage(mapId);
  } catch (error) {
    $("status").textContent = `error: ${error.message}`;
  }
}

async function refreshLanguage(mapId) {
  const base = `/maps/${encodeURIComponent(mapId)}`;
  const said = await getJSON(`${base}/descriptions`);
  $("descriptions").replaceChildren(...said.descriptions.map((d) => {
    const item = document.createElement("li");
    item.textContent = `“${d.text}” (after ${d.after} observations` +
      (d.source === "observation" ? ", with an observation)" : ")");
    return item;
  }));
  question = await getJSON(`${base}/question`);
  $("question").hidden = question === null;
  $("question-text").textContent = question === null ? "" : question.text;
  $("question").dataset.question = question === null ? "" : question.id;
  showWriteControls();
}

function writeToken() {
  return $("token-input").value.trim();
}

function showWriteControls() {
  const writer = writeToken() !== "";
  $("answer-buttons").hidden = !writer;
  $("describe-form").hidden = !writer;
}

async function postJSON(url, body) {
  const response = await fetch(url, {
    method: "POST",
    headers: { "Content-Type": "application/json", Authorization: `Bearer ${writeToken()}` },
    body: body === undefined ? undefined : JSON.stringify(body),
  });
  const answer = await response.json();
  if (!response.ok) {
    throw new Error([answer.error, ...(answer.details || [])].filter(Boolean).join("; "));
  }
  return answer;
}

async function say(path, body) {
  const mapId = $("map-select").value;
  try {
    await postJSON(`/maps/${encodeURIComponent(mapId)}/${path}`, body);
    $("language-status").textContent = "";
    await refresh(mapId);
  } catch (error) {
    $("language-status").textContent = `error: ${error.message}`;
  }
}

async function answer(yes) {
  if (question === null) return;
  const shown = question;
  if (!shown.asked) {
    // Only an asked question can be answered, and asking is a write: the person's
    // answer asks it first. If the map would now ask something else, show that instead.
    const mapId = $("map-select").value;
    let asked;
    try {
      asked = await postJSON(`/maps/${encodeURIComponent(mapId)}/question`);
    } catch (error) {
      $("language-status").textContent = `error: ${error.message}`;
      return;
    }
    if (asked === null || asked.id !== shown.id || asked.text !== shown.text) {
      $("language-status").textContent = "the map changed; this is its question now";
      await refresh(mapId);
      return;
    }
  }
  say("answers", { question_id: shown.id, yes });
}

function describe(event) {
  event.preventDefault();
  say("descriptions", { text: $("describe-input").value });
}

function follow(mapId) {
  if (events) events.close();
  events = new EventSource(`/maps/${encodeURIComponent(mapId)}/events`);
  events.addEventListener("map", () => refresh(mapId));
}

async function ask(event) {
  event.preventDefault();
  const mapId = $("map-select").value;
  let q = $("query-input").value;
  if (mapId && !/\bmap\s+\S+\s*$/.test(q)) q += ` map ${mapId}`;
  try {
    const answer = await getJSON(`/query?q=${encodeURIComponent(q)}`);
    $("query-result").textContent =
      `${answer.query}\n∈ [${answer.lower.toFixed(3)}, ${answer.upper.toFixed(3)}]` +
      (answer.posterior === null ? "" : `, posterior ${answer.posterior.toFixed(3)}`) +
      ` (${answer.engine}${answer.converged ? "" : ", not converged"})` +
      (answer.posterior === null ? "" : "\ninterval: the credal classification of the " +
       "region's objects; posterior: the region's label distribution (labels exclude " +
       "each other), so it may lie outside the interval");
  } catch (error) {
    $("query-result").textContent = `error: ${error.message}`;
  }
}

async function start() {
  const wanted = new URLSearchParams(location.search).get("map");
  const maps = await getJSON("/maps");
  const select = $("map-select");
  select.replaceChildren(...maps.map((m) => new Option(m.id, m.id)));
  const chosen = maps.find((m) => m.id === wanted) ?? maps.find((m) => m.id === "sample") ?? maps[0];
  if (!chosen) {
    $("status").textContent = "no maps yet";
    return;
  }
  select.value = chosen.id;
  select.addEventListener("change", () => { refresh(select.value); follow(select.value); });
  $("query-form").addEventListener("submit", ask);
  $("token-input").addEventListener("input", showWriteControls);
  $("answer-yes").addEventListener("click", () => answer(true));
  $("answer-no").addEventListener("click", () => answer(false));
  $("describe-form").addEventListener("submit", describe);
  await refresh(chosen.id);
  follow(chosen.id);
}

start();

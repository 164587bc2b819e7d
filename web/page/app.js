// The pong-web page: the world list (GET /api/worlds), and the frames of the watched worlds
// over the WebSocket /ws, each drawn on a canvas one frame pixel per canvas pixel (on = white,
// off = black). Message formats: docs/WEB.md, "The WebSocket". No library, nothing loaded from
// elsewhere.
"use strict";

const HEADER_BYTES = 48;
const FRAME_KIND = 1;
const ENCODING = { PACKED_BITS: 1, BYTES: 2, ROW_RUNS: 3 };
const ACTIONS = ["-", "UP", "DOWN", "STEADY"];
const HISTORY_FRAMES = 300;  // kept per world for pause and step back
const LIST_INTERVAL_MS = 1000;
const PERCEIVED_KEPT = 600;  // telemetry messages kept per world, matched to frames by step
const TRUTH_KEPT = 600;      // ground-truth replies kept per world, matched to frames by step
const TRUTH_COLOUR = "#00e5ff";
const PAINTS_KEPT = 20000;   // paint stamps kept for the latency benchmark
const LOCKSTEP_CLIP_FPS = 60;  // a lock-step world's clip plays at this rate
const OBJECT_COLOURS = ["#ff3b30", "#34c759", "#0a84ff", "#ffcc00", "#bf5af2", "#ff9f0a"];

const tiles = new Map();  // "source/world" -> tile
let socket = null;
let maxWatched = 16;
const pending = [];  // commands sent before the socket opened
// Flow control (the gateway's hello offers a window): every frame message is acknowledged
// once the page has taken it off the socket and decoded it, in one ack per burst of messages,
// so frames a busy page cannot take wait at the gateway, where a newer frame of their world
// replaces them, and not in the socket and the browser's receive queue. (The newest frame of a
// world is drawn at the next paint; an ack after the paint instead would hold every frame for
// one paint more, and cost frames whenever paints are late.)
let acking = false;
let unacked = 0;  // frame messages received since the last ack
let ackDue = false;

function sendAck() {
  ackDue = false;
  send({ cmd: "ack", frames: unacked });
  unacked = 0;
}

// Shared with the tests and the latency benchmark: the newest paint delays, in ms from the
// gateway's receipt of a frame to the paint that shows it, and the newest paints, each
// [source, world, episode, step, ms since the Unix epoch] stamped once the frame is drawn.
const worldsListed = new Map();  // "source/world" -> its /api/worlds entry
window.pongWeb = { tiles, paintDelaysMs: [], paints: [], framesReceived: 0, bytesReceived: 0 };

function key(source, world) { return source + "/" + world; }

function send(command) {
  const text = JSON.stringify(command);
  if (socket && socket.readyState === WebSocket.OPEN) socket.send(text);
  else pending.push(text);
}

function showError(message) {
  const element = document.getElementById("error");
  element.textContent = message;
  element.hidden = false;
}

// The header and the decoded pixels (one byte per pixel, 0 or 1) of a frame message.
function parseFrame(buffer) {
  const view = new DataView(buffer);
  if (buffer.byteLength < HEADER_BYTES || view.getUint8(0) !== FRAME_KIND) return null;
  const frame = {
    encoding: view.getUint8(1),
    action: view.getUint8(2),
    terminated: (view.getUint8(3) & 1) !== 0,
    truncated: (view.getUint8(3) & 2) !== 0,
    source: view.getUint16(4, true),
    width: view.getUint16(6, true),
    height: view.getUint16(8, true),
    episode: view.getUint32(12, true),
    step: view.getUint32(16, true),
    world: view.getBigUint64(24, true).toString(),
    reward: view.getFloat64(32, true),
    receivedMs: view.getFloat64(40, true),
  };
  frame.pixels = decodePixels(frame, new Uint8Array(buffer, HEADER_BYTES));
  return frame.pixels ? frame : null;
}

// docs/protocol.md, "Frames and encodings".
function decodePixels(frame, data) {
  const count = frame.width * frame.height;
  const pixels = new Uint8Array(count);
  if (frame.encoding === ENCODING.PACKED_BITS) {
    for (let i = 0; i < count; ++i) pixels[i] = (data[i >> 3] >> (7 - (i & 7))) & 1;
  } else if (frame.encoding === ENCODING.BYTES) {
    pixels.set(data.subarray(0, count));
  } else if (frame.encoding === ENCODING.ROW_RUNS) {
    let at = 0;
    const varint = () => {
      let value = 0;
      for (let shift = 0; shift < 35; shift += 7) {
        const byte = data[at++];
        value += (byte & 0x7f) * 2 ** shift;
        if ((byte & 0x80) === 0) return value;
      }
      return value;
    };
    for (let y = 0; y < frame.height; ++y) {
      const runs = varint();
      let x = 0;
      for (let r = 0; r < runs; ++r) {
        x += varint();
        const length = varint();
        pixels.fill(1, y * frame.width + x, y * frame.width + x + length);
        x += length;
      }
    }
  } else {
    return null;
  }
  return pixels;
}

function createTile(source, world) {
  const node = document.getElementById("tile-template").content.firstElementChild.cloneNode(true);
  const canvas = node.querySelector("canvas");
  canvas.dataset.world = world;
  canvas.dataset.source = source;
  node.querySelector(".title").textContent = "world " + world + " (source " + source + ")";
  const overlay = node.querySelector("canvas.overlay");
  const tile = { source, world, node, canvas, context: canvas.getContext("2d"), image: null,
                 overlay, overlayContext: overlay.getContext("2d"), perceived: new Map(),
                 overlayShown: null, history: [], shown: -1, paused: false, dirty: false,
                 truthCanvas: node.querySelector("canvas.truth"), truth: new Map(),
                 truthStatus: null, truthShown: null };
  tile.truthContext = tile.truthCanvas.getContext("2d");
  node.querySelector(".close").onclick = () => unwatch(source, world);
  node.querySelector(".pause").onclick = () => setPaused(tile, !tile.paused);
  node.querySelector(".back").onclick = () => showAt(tile, tile.shown - 1);
  node.querySelector(".forward").onclick = () => showAt(tile, tile.shown + 1);
  node.querySelector(".history").oninput = (e) => showAt(tile, Number(e.target.value));
  node.querySelector(".save").onclick = () => savePng(tile);
  node.querySelector(".show-truth").onchange = () => { tile.dirty = tile.history.length > 0; };
  node.querySelector(".clip").onclick = () => saveClip(tile);
  document.getElementById("grid").appendChild(node);
  return tile;
}

function setPaused(tile, paused) {
  tile.paused = paused;
  tile.node.querySelector(".pause").textContent = paused ? "play" : "pause";
  if (!paused) showAt(tile, tile.history.length - 1);
}

function showAt(tile, index) {
  if (tile.history.length === 0) return;
  index = Math.max(0, Math.min(tile.history.length - 1, index));
  if (index !== tile.history.length - 1 && !tile.paused) setPaused(tile, true);
  tile.shown = index;
  tile.dirty = true;
}

function draw(tile) {
  const frame = tile.history[tile.shown];
  if (tile.canvas.width !== frame.width || tile.canvas.height !== frame.height || !tile.image) {
    tile.canvas.width = frame.width;
    tile.canvas.height = frame.height;
    tile.image = tile.context.createImageData(frame.width, frame.height);
  }
  const rgba = tile.image.data;
  const pixels = frame.pixels;
  for (let i = 0, j = 0; i < pixels.length; ++i, j += 4) {
    const value = pixels[i] ? 255 : 0;
    rgba[j] = value; rgba[j + 1] = value; rgba[j + 2] = value; rgba[j + 3] = 255;
  }
  tile.context.putImageData(tile.image, 0, 0);
  tile.canvas.dataset.episode = frame.episode;
  tile.canvas.dataset.step = frame.step;
  const back = tile.history.length - 1 - tile.shown;
  tile.node.querySelector(".info").textContent =
      "episode " + frame.episode + " step " + frame.step + " reward " + frame.reward +
      " action " + (ACTIONS[frame.action] || "-") +
      (frame.terminated ? " terminated" : "") + (frame.truncated ? " truncated" : "") +
      (back > 0 ? " (" + back + " back)" : "");
  drawPerceived(tile, frame);
  drawTruth(tile, frame);
  const slider = tile.node.querySelector(".history");
  slider.max = tile.history.length - 1;
  slider.value = tile.shown;
}

// The agent's telemetry of the frame shown (bootstrap-agent --telemetry through pong-web
// --telemetry): each object's tracker box and centroid over the frame, and a panel of the
// surface values, the action and the reward.
function drawPerceived(tile, frame) {
  const perceived = tile.perceived.get(frame.episode + "/" + frame.step) || null;
  const overlay = tile.overlay;
  if (overlay.width !== frame.width || overlay.height !== frame.height) {
    overlay.width = frame.width;
    overlay.height = frame.height;
  }
  const context = tile.overlayContext;
  context.clearRect(0, 0, overlay.width, overlay.height);
  tile.overlayShown = perceived;
  const panel = tile.node.querySelector(".perceived");
  if (!perceived) {
    panel.hidden = tile.perceived.size === 0;
    if (!panel.hidden) panel.textContent = "agent: no telemetry for this frame";
    return;
  }
  context.lineWidth = 1;
  perceived.objects.forEach((object, i) => {
    if (!object.tracked) return;
    const [left, top, right, bottom] = object.box;
    context.strokeStyle = OBJECT_COLOURS[i % OBJECT_COLOURS.length];
    context.strokeRect(left - 1.5, top - 1.5, right - left + 4, bottom - top + 4);
    const [cx, cy] = object.centroid;
    context.fillStyle = context.strokeStyle;
    context.fillRect(Math.round(cx) - 3, Math.round(cy), 7, 1);
    context.fillRect(Math.round(cx), Math.round(cy) - 3, 1, 7);
  });
  const value = (v) => (v === null ? "  -  " : v.toFixed(1).padStart(6));
  panel.hidden = false;
  // The qualitative state: each derived variable's value and [-]/[0]/[+], those the agent's
  // features use marked with *.
  const derived = (perceived.derived || []).map(([name, v, qual, inUse]) =>
      (inUse ? "*" : " ") + name + " " + (qual || "n/a") + (v === null ? "" : " " + v.toFixed(1)));
  panel.textContent =
      "agent " + perceived.agent + "  action " + (ACTIONS[perceived.action] || "-") +
      "  reward " + perceived.reward + "\n" +
      perceived.surface.map(([name, v]) => name.padEnd(4) + value(v)).join("  ") + "\n" +
      perceived.objects.map((o) => o.name + (o.tracked ? " [" + o.box.join(",") + "]"
                                                         : " lost")).join("  ") +
      (derived.length > 0 ? "\nqualitative state (* in use):\n" +
                                derived.map((d, i) => d.padEnd(24) + (i % 2 === 1 ? "\n" : ""))
                                    .join("").trimEnd()
                          : "");
}

// What the agent learned (a "learned" telemetry message): the static background beside the
// frame, Table I as learned, the variables and refinement's decisions.
function drawLearned(tile, message) {
  const learned = message.learned;
  const details = tile.node.querySelector(".learned");
  details.hidden = false;
  tile.learned = message;
  const canvas = details.querySelector("canvas.background");
  canvas.width = learned.width;
  canvas.height = learned.height;
  if (learned.width > 0) {
    const bytes = Uint8Array.from(atob(learned.background), (c) => c.charCodeAt(0));
    const context = canvas.getContext("2d");
    const image = context.createImageData(learned.width, learned.height);
    for (let i = 0; i < learned.width * learned.height; ++i) {
      const v = ((bytes[i >> 3] >> (7 - (i & 7))) & 1) ? 255 : 0;
      image.data[4 * i] = v; image.data[4 * i + 1] = v; image.data[4 * i + 2] = v;
      image.data[4 * i + 3] = 255;
    }
    context.putImageData(image, 0, 0);
  }
  const body = details.querySelector(".objects tbody");
  body.replaceChildren();
  for (const object of learned.objects) {
    const row = document.createElement("tr");
    cell(row, object.name);
    cell(row, object.percepts.filter((p) => p.static)
                  .map((p) => p.name + " " + p.mean.toFixed(1)).join(", ") || "-");
    cell(row, object.percepts.filter((p) => !p.static).map((p) => p.name).join(", ") || "-");
    cell(row, (100 * object.presence).toFixed(0) + "%");
    body.appendChild(row);
  }
  const inUse = new Set(learned.variables_in_use);
  details.querySelector(".variables").textContent =
      "surface: " + learned.surface_variables.join(", ") + "\nderived (* in use): " +
      learned.derived_variables.map((v) => (inUse.has(v) ? "*" : "") + v).join(", ");
  const r = learned.refinement;
  details.querySelector(".refinement").textContent = r === null ? "refinement: not yet" :
      "refinement (" + r.method + ") after episode " + r.after_episode + ", " +
      r.evaluation_episodes + " evaluation episodes:\n" +
      r.contributions.map((c) => (c.kept ? "  kept    " : "  dropped ") + c.variable +
                                     "  " + c.mean_hits.toFixed(2) + " hits").join("\n") +
      "\nkept: " + r.kept.join(", ") +
      (r.redundant.length > 0 ? "\nredundant: " + r.redundant.join(", ") : "") +
      (r.kept_all_fallback ? "\n(every variable would have gone: all kept)" : "");
}

function onPerceived(message) {
  const tile = tiles.get(key(message.source, message.world));
  if (!tile) return;
  if (message.type === "learned") {
    drawLearned(tile, message);
    return;
  }
  const k = message.episode + "/" + message.step;
  tile.perceived.set(k, message);
  if (tile.perceived.size > PERCEIVED_KEPT) {
    tile.perceived.delete(tile.perceived.keys().next().value);
  }
  const frame = tile.history[tile.shown];
  if (frame && frame.episode === message.episode && frame.step === message.step) {
    tile.dirty = true;
  }
}

// The server's ground truth of the frame shown (pong-server --ground-truth, asked by the
// gateway): each object's true rectangle, as the world renders it (pucks rounded to the
// pixel), outlined one pixel outside it, dashed; and a panel listing them. When the server
// does not serve it, the panel says so and why.
function drawTruth(tile, frame) {
  const canvas = tile.truthCanvas;
  if (canvas.width !== frame.width || canvas.height !== frame.height) {
    canvas.width = frame.width;
    canvas.height = frame.height;
  }
  const context = tile.truthContext;
  context.clearRect(0, 0, canvas.width, canvas.height);
  tile.truthShown = null;
  const panel = tile.node.querySelector(".truth-panel");
  const status = tile.truthStatus;
  panel.hidden = status === null;
  if (status === null) return;
  panel.dataset.available = status.available;
  if (!status.available) {
    panel.textContent = "ground truth: " + status.message;
    return;
  }
  const truth = tile.truth.get(frame.episode + "/" + frame.step);
  if (!truth) {
    panel.textContent = "ground truth: none for this frame";
    return;
  }
  const boxes = truth.objects.map((o) => ({ name: o.name, x: Math.floor(o.x + 0.5),
                                            y: Math.floor(o.y + 0.5), width: o.width,
                                            height: o.height }));
  const shown = tile.node.querySelector(".show-truth").checked;
  if (shown) {
    context.strokeStyle = TRUTH_COLOUR;
    context.lineWidth = 1;
    context.setLineDash([2, 2]);
    for (const b of boxes) context.strokeRect(b.x - 0.5, b.y - 0.5, b.width + 1, b.height + 1);
    tile.truthShown = { episode: frame.episode, step: frame.step, boxes };
  }
  panel.textContent = "ground truth" + (shown ? " (dashed)" : "") + ":\n" +
      truth.objects.map((o) => o.name + " (" + o.x.toFixed(1) + ", " + o.y.toFixed(1) + ") " +
                                o.width + "x" + o.height + " v (" + o.vx.toFixed(2) + ", " +
                                o.vy.toFixed(2) + ")").join("\n");
}

function onTruth(message) {
  const tile = tiles.get(key(message.source, message.world));
  if (!tile) return;
  if (message.type === "truth_status") {
    tile.truthStatus = message;
    tile.dirty = tile.history.length > 0;
    return;
  }
  tile.truth.set(message.episode + "/" + message.step, message);
  if (tile.truth.size > TRUTH_KEPT) tile.truth.delete(tile.truth.keys().next().value);
  const frame = tile.history[tile.shown];
  if (frame && frame.episode === message.episode && frame.step === message.step) {
    tile.dirty = true;
  }
}

function download(blob, name) {
  const link = document.createElement("a");
  link.href = URL.createObjectURL(blob);
  link.download = name;
  link.click();
  setTimeout(() => URL.revokeObjectURL(link.href), 10000);
}

// A clip: the frames kept up to the one shown (at most the count chosen) as an animated PNG
// (APNG: every browser plays it, and any PNG viewer shows its first frame), 1-bit grayscale,
// one frame pixel per image pixel, each frame shown for one step of the world's tick rate
// (LOCKSTEP_CLIP_FPS for a lock-step world). Made in the page: PNG chunks, CRC-32, and zlib
// through the browser's CompressionStream.
const CRC_TABLE = (() => {
  const table = new Uint32Array(256);
  for (let n = 0; n < 256; ++n) {
    let c = n;
    for (let k = 0; k < 8; ++k) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
    table[n] = c >>> 0;
  }
  return table;
})();

function crc32(bytes) {
  let c = 0xffffffff;
  for (let i = 0; i < bytes.length; ++i) c = CRC_TABLE[(c ^ bytes[i]) & 0xff] ^ (c >>> 8);
  return (c ^ 0xffffffff) >>> 0;
}

// One PNG chunk: length, type, data, CRC of type and data.
function pngChunk(type, data) {
  const chunk = new Uint8Array(12 + data.length);
  const view = new DataView(chunk.buffer);
  view.setUint32(0, data.length);
  for (let i = 0; i < 4; ++i) chunk[4 + i] = type.charCodeAt(i);
  chunk.set(data, 8);
  view.setUint32(8 + data.length, crc32(chunk.subarray(4, 8 + data.length)));
  return chunk;
}

function bigEndian(...fields) {  // [value, bytes] pairs
  const out = new Uint8Array(fields.reduce((n, [, bytes]) => n + bytes, 0));
  const view = new DataView(out.buffer);
  let at = 0;
  for (const [value, bytes] of fields) {
    if (bytes === 4) view.setUint32(at, value);
    else if (bytes === 2) view.setUint16(at, value);
    else view.setUint8(at, value);
    at += bytes;
  }
  return out;
}

async function deflate(bytes) {
  const stream = new Blob([bytes]).stream().pipeThrough(new CompressionStream("deflate"));
  return new Uint8Array(await new Response(stream).arrayBuffer());
}

// Scanlines of a 1-bit grayscale PNG (filter 0; 1 = white, as a frame's "on").
function scanlines(frame) {
  const rowBytes = Math.ceil(frame.width / 8);
  const raw = new Uint8Array((rowBytes + 1) * frame.height);
  for (let y = 0; y < frame.height; ++y) {
    const row = y * (rowBytes + 1) + 1;
    for (let x = 0; x < frame.width; ++x) {
      if (frame.pixels[y * frame.width + x]) raw[row + (x >> 3)] |= 0x80 >> (x & 7);
    }
  }
  return raw;
}

async function encodeApng(frames, fps) {
  const { width, height } = frames[0];
  const parts = [Uint8Array.of(0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a),
                 pngChunk("IHDR", bigEndian([width, 4], [height, 4], [1, 1], [0, 1], [0, 1],
                                            [0, 1], [0, 1])),
                 pngChunk("acTL", bigEndian([frames.length, 4], [0, 4]))];
  let sequence = 0;
  for (let i = 0; i < frames.length; ++i) {
    parts.push(pngChunk("fcTL", bigEndian([sequence++, 4], [width, 4], [height, 4], [0, 4],
                                          [0, 4], [1, 2], [fps, 2], [0, 1], [0, 1])));
    const data = await deflate(scanlines(frames[i]));
    if (i === 0) {
      parts.push(pngChunk("IDAT", data));
    } else {
      const fdat = new Uint8Array(4 + data.length);
      new DataView(fdat.buffer).setUint32(0, sequence++);
      fdat.set(data, 4);
      parts.push(pngChunk("fdAT", fdat));
    }
  }
  parts.push(pngChunk("IEND", new Uint8Array(0)));
  return new Blob(parts, { type: "image/apng" });
}

async function saveClip(tile) {
  const last = tile.history[tile.shown];
  if (!last) return;
  const wanted = Number(tile.node.querySelector(".clip-frames").value);
  const frames = [];
  for (let i = tile.shown; i >= 0 && frames.length < wanted; --i) {
    const frame = tile.history[i];
    if (frame.width !== last.width || frame.height !== last.height) break;
    frames.unshift(frame);
  }
  const listed = worldsListed.get(key(tile.source, tile.world));
  const rate = listed && listed.tick_rate_hz > 0 ? listed.tick_rate_hz : LOCKSTEP_CLIP_FPS;
  const fps = Math.max(1, Math.min(65535, Math.round(rate)));
  const state = tile.node.querySelector(".clip-state");
  state.textContent = "making a clip of " + frames.length + " frames";
  const blob = await encodeApng(frames, fps);
  const first = frames[0];
  const name = "world-" + tile.world + "-e" + first.episode + "-s" + first.step + "-to-e" +
               last.episode + "-s" + last.step + ".png";
  window.pongWeb.lastClip = { name, frames: frames.length, fps, bytes: blob.size,
                              steps: frames.map((f) => [f.episode, f.step]) };
  state.textContent = frames.length + " frames at " + fps + " frames/s: " + name;
  download(blob, name);
}

function savePng(tile) {
  const frame = tile.history[tile.shown];
  if (!frame) return;
  tile.canvas.toBlob((blob) => download(
      blob, "world-" + tile.world + "-e" + frame.episode + "-s" + frame.step + ".png"),
      "image/png");
}

function onFrame(frame) {
  const tile = tiles.get(key(frame.source, frame.world));
  if (!tile) return;
  ++window.pongWeb.framesReceived;
  tile.history.push(frame);
  if (tile.history.length > HISTORY_FRAMES) {
    tile.history.shift();
    if (tile.paused) tile.shown = Math.max(0, tile.shown - 1);
  }
  if (!tile.paused) {
    tile.shown = tile.history.length - 1;
    tile.dirty = true;
  }
}

function paint() {
  const { paints, paintDelaysMs } = window.pongWeb;
  for (const tile of tiles.values()) {
    if (!tile.dirty) continue;
    tile.dirty = false;
    draw(tile);
    const frame = tile.history[tile.shown];
    if (tile.paused || frame === tile.stamped) continue;  // each frame's first paint only
    tile.stamped = frame;
    // Stamped after drawing, on the same clock as the gateway's receipt (the machine's).
    const now = performance.timeOrigin + performance.now();
    paintDelaysMs.push(now - frame.receivedMs);
    paints.push([tile.source, tile.world, frame.episode, frame.step, now]);
  }
  if (paintDelaysMs.length > 10000) paintDelaysMs.splice(0, paintDelaysMs.length - 10000);
  if (paints.length > PAINTS_KEPT) paints.splice(0, paints.length - PAINTS_KEPT);
  requestAnimationFrame(paint);
}

function updateCount() {
  document.getElementById("watch-count").textContent = tiles.size;
  document.getElementById("grid").classList.toggle("one", tiles.size === 1);
}

function watch(source, world) {
  const k = key(source, world);
  if (tiles.has(k)) return;
  if (tiles.size >= maxWatched) {
    showError("at most " + maxWatched + " worlds at once: close one first");
    return;
  }
  tiles.set(k, createTile(source, world));
  updateCount();
  send({ cmd: "watch", world, source });
}

function unwatch(source, world) {
  const k = key(source, world);
  const tile = tiles.get(k);
  if (!tile) return;
  tile.node.remove();
  tiles.delete(k);
  updateCount();
  send({ cmd: "unwatch", world, source });
}

function connect() {
  socket = new WebSocket((location.protocol === "https:" ? "wss://" : "ws://") + location.host +
                         "/ws");
  socket.binaryType = "arraybuffer";
  const status = document.getElementById("connection");
  socket.onopen = () => {
    status.textContent = "connected";
    while (pending.length > 0) socket.send(pending.shift());
  };
  socket.onmessage = (event) => {
    if (typeof event.data === "string") {
      const message = JSON.parse(event.data);
      if (message.type === "hello") {
        maxWatched = message.max_watched;
        document.getElementById("watch-max").textContent = maxWatched;
        window.pongWeb.allowControl = message.allow_control;
        if (message.allow_control) showPlay(1);
        if (message.ack_window > 0) {
          acking = true;
          send({ cmd: "ack", frames: 0 });  // announces the acks
        }
      } else if (message.type === "perceived" || message.type === "learned") {
        onPerceived(message);
      } else if (message.type === "truth" || message.type === "truth_status") {
        onTruth(message);
      } else if (message.type === "created") {
        onCreated(message);
      } else if (message.type === "error") {
        showError("gateway: " + message.message);
      }
      return;
    }
    window.pongWeb.bytesReceived += event.data.byteLength;
    ++unacked;
    const frame = parseFrame(event.data);
    if (frame) onFrame(frame);
    if (acking && !ackDue) {
      ackDue = true;
      setTimeout(sendAck, 0);  // after the messages already received
    }
  };
  socket.onclose = (event) => {
    status.textContent = "disconnected (" + event.code + ")";
  };
}

function cell(row, text) {
  const td = document.createElement("td");
  td.textContent = text;
  row.appendChild(td);
  return td;
}

async function refreshWorlds() {
  try {
    const response = await fetch("/api/worlds", { cache: "no-store" });
    const list = await response.json();
    if (window.pongWeb.allowControl) showPlay(list.sources.length);
    document.getElementById("sources").textContent = list.sources.map((s, i) =>
        "source " + i + ": " + s.server + (s.error ? " (" + s.error + ")" : "")).join("; ");
    const body = document.querySelector("#worlds tbody");
    body.replaceChildren();
    worldsListed.clear();
    for (const w of list.worlds) {
      worldsListed.set(key(w.source, w.id), w);
      const row = document.createElement("tr");
      row.dataset.world = w.id;
      cell(row, w.source);
      cell(row, w.id);
      cell(row, w.width ? w.width + " x " + w.height : "");
      cell(row, w.mode + (w.tick_rate_hz > 0 ? " " + w.tick_rate_hz + " Hz" : ""));
      cell(row, w.episode);
      cell(row, w.step);
      cell(row, w.idle_seconds.toFixed(1));
      const button = document.createElement("button");
      button.textContent = tiles.has(key(w.source, w.id)) ? "watching" : "watch";
      button.onclick = () => watch(w.source, w.id);
      cell(row, "").appendChild(button);
      body.appendChild(row);
    }
    document.getElementById("no-worlds").hidden = list.worlds.length > 0;
  } catch (error) {
    document.getElementById("sources").textContent = "world list unavailable: " + error;
  }
  setTimeout(refreshWorlds, LIST_INTERVAL_MS);
}

// Experiments (pong-web --experiment DIR): every arm's learning curve, mean hits per episode
// with its 95% band, as the gateway computes them from every unit file written so far. The
// page keeps every point; drawing only buckets them when there are more episodes than pixels.
// Smoothing is a trailing mean: a point depends on its episode and the ones before it only,
// so a point drawn never changes when later episodes come.
const EXPERIMENT_INTERVAL_MS = 1000;
const CURVE_COLOURS = ["#555555", "#0a84ff", "#ff3b30", "#34c759", "#bf5af2", "#ff9f0a",
                       "#00a0a0", "#a05000", "#ff2d92", "#5856d6", "#8e8e00", "#006400"];
window.pongWeb.experiments = [];      // the latest /api/experiments answer, every point
window.pongWeb.experimentRows = [];   // per experiment, the rows it held at each refresh

function formatSeconds(s) {
  s = Math.round(s);
  const h = Math.floor(s / 3600), m = Math.floor((s % 3600) / 60), sec = s % 60;
  return (h > 0 ? h + ":" + String(m).padStart(2, "0") : String(m)) + ":" +
         String(sec).padStart(2, "0");
}

// Trailing mean over `span` points of each field of `points` (episode order).
function smooth(points, span) {
  if (span <= 1) return points;
  return points.map((p, i) => {
    const from = Math.max(0, i - span + 1);
    const part = points.slice(from, i + 1);
    const avg = (f) => part.reduce((sum, q) => sum + q[f], 0) / part.length;
    return { episode: p.episode, trials: p.trials, mean: avg("mean"), low: avg("low"),
             high: avg("high") };
  });
}

// One column per screen pixel at most: the points of a column drawn as their range.
function bucket(points, toX) {
  const columns = [];
  for (const p of points) {
    const x = Math.round(toX(p.episode));
    const last = columns[columns.length - 1];
    if (last && last.x === x) {
      last.meanMin = Math.min(last.meanMin, p.mean);
      last.meanMax = Math.max(last.meanMax, p.mean);
      last.low = Math.min(last.low, p.low);
      last.high = Math.max(last.high, p.high);
    } else {
      columns.push({ x, meanMin: p.mean, meanMax: p.mean, low: p.low, high: p.high });
    }
  }
  return columns;
}

function drawCurves(canvas, experiment, span) {
  const ratio = Math.max(1, Math.round(window.devicePixelRatio || 1));
  const cssWidth = 640, cssHeight = 280;
  if (canvas.width !== cssWidth * ratio) {
    canvas.width = cssWidth * ratio;
    canvas.height = cssHeight * ratio;
  }
  const context = canvas.getContext("2d");
  context.setTransform(ratio, 0, 0, ratio, 0, 0);
  context.clearRect(0, 0, cssWidth, cssHeight);
  const left = 40, right = cssWidth - 10, top = 10, bottom = cssHeight - 30;
  const curves = experiment.curves.map((points) => smooth(points, span));
  const episodes = Math.max(experiment.episodes, 1);
  let yMax = 1;
  for (const points of curves) for (const p of points) yMax = Math.max(yMax, p.high);
  yMax = Math.ceil(yMax);
  const toX = (e) => left + (episodes === 1 ? 0 : (e - 1) / (episodes - 1)) * (right - left);
  const toY = (v) => bottom - Math.max(0, v) / yMax * (bottom - top);
  context.strokeStyle = "#999";
  context.fillStyle = "#444";
  context.font = "11px sans-serif";
  context.lineWidth = 1;
  context.beginPath();
  context.moveTo(left, top); context.lineTo(left, bottom); context.lineTo(right, bottom);
  context.stroke();
  for (const v of [0, yMax / 2, yMax]) {
    context.fillText(String(Math.round(v * 10) / 10), 4, toY(v) + 4);
  }
  for (const e of [1, Math.round((episodes + 1) / 2), episodes]) {
    context.fillText(String(e), toX(e) - 4, bottom + 14);
  }
  context.fillText("episode", (left + right) / 2 - 20, bottom + 26);
  context.fillText("mean hits", left + 6, top + 4);
  curves.forEach((points, arm) => {
    if (points.length === 0) return;
    const colour = CURVE_COLOURS[arm % CURVE_COLOURS.length];
    const columns = bucket(points, toX);
    context.globalAlpha = 0.18;
    context.fillStyle = colour;
    context.beginPath();
    columns.forEach((c, i) => (i === 0 ? context.moveTo(c.x, toY(c.high))
                                        : context.lineTo(c.x, toY(c.high))));
    for (let i = columns.length - 1; i >= 0; --i) context.lineTo(columns[i].x, toY(columns[i].low));
    context.closePath();
    context.fill();
    context.globalAlpha = 1;
    context.strokeStyle = colour;
    context.lineWidth = 1.5;
    context.beginPath();
    columns.forEach((c, i) => {
      if (i === 0) context.moveTo(c.x, toY(c.meanMin));
      else context.lineTo(c.x, toY(c.meanMin));
      if (c.meanMax !== c.meanMin) context.lineTo(c.x, toY(c.meanMax));
    });
    context.stroke();
  });
}

const experimentNodes = [];

function showExperiment(experiment, index) {
  if (!experimentNodes[index]) {
    const node = document.getElementById("experiment-template").content.firstElementChild
                     .cloneNode(true);
    node.dataset.index = index;
    node.querySelector(".curves-csv").href = "/api/experiments/" + index + "/curves.csv";
    node.querySelector(".rows-csv").href = "/api/experiments/" + index + "/rows.csv";
    document.getElementById("experiments").appendChild(node);
    experimentNodes[index] = node;
  }
  const node = experimentNodes[index];
  node.querySelector(".title").textContent =
      (experiment.experiment || "experiment") + " (" + experiment.dir + ")";
  let progress;
  if (experiment.arms.length === 0) {
    progress = experiment.error || "waiting for the experiment to start";
  } else {
    progress = experiment.trials_done + " of " + experiment.trials_planned + " trials done, " +
        experiment.units_done + " of " + experiment.units_total + " units, " +
        experiment.rows + " rows; " +
        (experiment.finished ? "finished"
                             : experiment.eta_seconds === null
                                   ? "ETA: after two units"
                                   : "ETA " + formatSeconds(experiment.eta_seconds));
    if (experiment.error) progress += " (" + experiment.error + ")";
  }
  node.querySelector(".progress").textContent = progress;
  node.dataset.rows = experiment.rows;
  const legend = node.querySelector(".legend");
  legend.replaceChildren();
  experiment.arms.forEach((arm, i) => {
    const item = document.createElement("span");
    const swatch = document.createElement("span");
    swatch.className = "swatch";
    swatch.style.background = CURVE_COLOURS[i % CURVE_COLOURS.length];
    item.appendChild(swatch);
    const curve = experiment.curves[i];
    const n = curve.length > 0 ? curve[curve.length - 1].trials : 0;
    item.appendChild(document.createTextNode(arm + " (" + n + " trials)"));
    legend.appendChild(item);
  });
  drawCurves(node.querySelector("canvas"), experiment,
             Number(document.getElementById("smoothing").value));
}

function drawExperiments() {
  window.pongWeb.experiments.forEach(showExperiment);
}

async function refreshExperiments() {
  let more = true;
  try {
    const response = await fetch("/api/experiments", { cache: "no-store" });
    const list = (await response.json()).experiments;
    window.pongWeb.experiments = list;
    document.getElementById("experiments-section").hidden = list.length === 0;
    list.forEach((experiment, i) => {
      const rows = window.pongWeb.experimentRows[i] || (window.pongWeb.experimentRows[i] = []);
      if (rows.length === 0 || rows[rows.length - 1] !== experiment.rows) rows.push(experiment.rows);
    });
    drawExperiments();
    more = list.length > 0;
  } catch (error) {
    document.getElementById("experiments").textContent = "experiments unavailable: " + error;
  }
  if (more) setTimeout(refreshExperiments, EXPERIMENT_INTERVAL_MS);
}

document.getElementById("smoothing").onchange = drawExperiments;

// Playing (pong-web --allow-control): the page creates a real-time world, watches it, and
// sends the keyboard's action to it: up or down while the key is held, steady when released.
// The action is sent again every second so that the world, which the gateway owns, is not
// reaped as idle while a person holds still.
const PLAY_RESEND_MS = 1000;
const played = new Map();  // "source/world" -> the current action
let playFocus = null;      // the key of the world the keyboard plays

function act(k, action) {
  if (!played.has(k)) return;
  played.set(k, action);
  const [source, world] = k.split("/");
  send({ cmd: "act", world, source: Number(source), action });

  document.getElementById("play-state").textContent = "world " + world + ": " + action;
}

function onCreated(message) {
  const k = key(message.source, message.world);
  played.set(k, "steady");
  playFocus = k;
  watch(message.source, message.world);
  const tile = tiles.get(k);
  if (tile) {
    tile.node.classList.add("played");
    tile.node.querySelector(".title").textContent += " - yours to play";
  }
  document.getElementById("play-state").textContent =
      "playing world " + message.world + " at " + message.tick_rate_hz + " steps/s";
}

const PLAY_KEYS = { ArrowUp: "up", w: "up", W: "up", ArrowDown: "down", s: "down", S: "down" };

document.addEventListener("keydown", (event) => {
  const action = PLAY_KEYS[event.key];
  if (!action || playFocus === null || event.target.tagName === "INPUT") return;
  event.preventDefault();
  if (played.get(playFocus) !== action) act(playFocus, action);
});
document.addEventListener("keyup", (event) => {
  const action = PLAY_KEYS[event.key];
  if (!action || playFocus === null) return;
  if (played.get(playFocus) === action) act(playFocus, "steady");
});

function showPlay(sources) {
  document.getElementById("play-section").hidden = false;
  const select = document.getElementById("play-source");
  if (select.options.length === sources) return;
  select.replaceChildren();
  for (let i = 0; i < sources; ++i) {
    const option = document.createElement("option");
    option.value = i;
    option.textContent = String(i);
    select.appendChild(option);
  }
}

document.getElementById("play-create").onclick = () => {
  send({ cmd: "create", source: Number(document.getElementById("play-source").value || 0),
         tick_rate_hz: Number(document.getElementById("play-rate").value) });
  document.getElementById("play-state").textContent = "creating a world";
};

setInterval(() => {
  for (const [k, action] of played) {
    if (tiles.has(k)) act(k, action);
  }
}, PLAY_RESEND_MS);

connect();
const params = new URLSearchParams(location.search);
for (const world of params.getAll("world")) watch(Number(params.get("source") || 0), world);
refreshWorlds();
refreshExperiments();
requestAnimationFrame(paint);

// The page: recordings list, classes, exports and import, and the keys of the frame editor.
// Text from the server (names, classes, problems) is only ever set through textContent.

import { api } from "./api.js";
import { FrameCanvas } from "./canvas_view.js";
import { FrameEditor } from "./frame_editor.js";
import { bindingFor, fillHelp } from "./keys.js";

const $ = (id) => document.getElementById(id);
const TIMELINE_COLORS = {
  none: "#3a3a40",
  pre: "#1e90ff",
  filled: "#ff9f1a",
  hand: "#2e9c40",
  verified: "#4cff4c",
};
let recordings = [];

const canvas = new FrameCanvas($("frame-canvas"), {
  onDrawn: (box) => editor.addBox(box),
  onChanged: (index, box) => editor.changeBox(index, box),
  onSelected: (index) => editor.select(index),
});
const editor = new FrameEditor(canvas, { showFrame, showStatus, showConflict, showSaved });
let listRefresh = null;

function showSaved() {
  clearTimeout(listRefresh);
  listRefresh = setTimeout(loadRecordings, 1500);
}

function showStatus(text, kind) {
  $("status").textContent = text;
  $("status").className = kind;
}

function showConflict(conflict) {
  $("conflict").hidden = conflict === null;
  if (conflict) {
    const version = conflict.theirs.version;
    $("conflict-text").textContent =
      `Frame ${conflict.index} was changed elsewhere (now version ${version}); your change is not saved.`;
  }
}

function frameKind(frame) {
  if (frame.verified) return "verified";
  if (frame.boxes.some((box) => box.source === "hand" || box.source === "imported")) return "hand";
  if (frame.boxes.some((box) => box.source === "pre")) return "pre";
  if (frame.boxes.length) return "filled";
  return frame.version > 0 ? "hand" : "none";
}

function showFrame(ed) {
  const frame = ed.current;
  $("frame-label").textContent = `frame ${ed.index + 1} / ${ed.frameCount}`;
  const flags = $("frame-flags");
  const count = frame.boxes.length === 1 ? "1 box" : `${frame.boxes.length} boxes`;
  const labeled = frame.version === 0 && !frame.boxes.length ? "unlabeled" : count;
  flags.textContent = `${labeled} · ${frame.verified ? "VERIFIED" : "not verified"}`;
  flags.className = frame.verified ? "verified" : "";
  $("class-label").textContent = `class: ${ed.className}`;
  $("scrubber").max = String(ed.frameCount - 1);
  $("scrubber").value = String(ed.index);
  $("carry").checked = ed.carryForward;
  history.replaceState(null, "", `#recording=${encodeURIComponent(ed.name)}&frame=${ed.index}`);
  drawTimeline(ed);
  showClasses(ed.classes);
}

function drawTimeline(ed) {
  const timeline = $("timeline");
  timeline.width = timeline.clientWidth || 600;
  const context = timeline.getContext("2d");
  const step = timeline.width / ed.frameCount;
  for (let index = 0; index < ed.frameCount; index += 1) {
    const frame = ed.frame(index);
    context.fillStyle = TIMELINE_COLORS[frameKind(frame)];
    context.fillRect(index * step, 0, Math.ceil(step), 10);
    if (frame.keyframe) {
      context.fillStyle = "#ffffff";
      context.fillRect(index * step, 10, Math.max(1, step), 4);
    }
  }
  context.fillStyle = "#ff3b3b";
  context.fillRect(ed.index * step, 0, Math.max(2, step), 14);
}

function showClasses(classes) {
  const list = $("classes");
  list.replaceChildren();
  classes.forEach((name, index) => {
    const item = document.createElement("li");
    item.textContent = `${index + 1}: ${name}`;
    item.dataset.name = name;
    if (index === 0) item.className = "default";
    if (classes.length > 1) {
      const remove = document.createElement("button");
      remove.type = "button";
      remove.textContent = "×";
      remove.title = `remove ${name}`;
      remove.addEventListener("click", () => saveClasses(classes.filter((other) => other !== name)));
      item.append(remove);
    }
    list.append(item);
  });
}

async function saveClasses(classes) {
  try {
    const data = await api("PUT", "/api/classes", { classes });
    if (editor.name) {
      editor.classes = data.classes;
      editor.refresh();
    } else showClasses(data.classes);
  } catch (error) {
    showStatus(`classes not saved: ${error.detail || error.message}`, "error");
  }
}

async function loadRecordings() {
  recordings = (await api("GET", "/api/recordings")).recordings;
  const body = $("recordings").tBodies[0];
  body.replaceChildren();
  for (const recording of recordings) {
    const row = body.insertRow();
    row.dataset.name = recording.name;
    row.insertCell().textContent = recording.name;
    if (recording.problem) {
      row.className = "broken";
      const cell = row.insertCell();
      cell.colSpan = 3;
      cell.textContent = `broken: ${recording.problem}`;
      if (recording.recoverable) {
        const recover = document.createElement("button");
        recover.type = "button";
        recover.textContent = "Recover";
        recover.addEventListener("click", () => recoverRecording(recording.name));
        cell.append(" ", recover);
      }
      continue;
    }
    row.insertCell().textContent = [recording.bowl, recording.food, recording.position].join(" · ");
    const frames = row.insertCell();
    frames.textContent = String(recording.frame_count);
    if (recording.recovery) {
      frames.title = recording.recovery;
      frames.append(` (${recording.recovery})`);
    }
    const progress = recording.progress;
    row.insertCell().textContent = `${progress.annotated} / ${progress.verified} / ${progress.pre_annotated}`;
    row.classList.toggle("open", recording.name === editor.name);
    row.addEventListener("click", () => openRecording(recording.name, 0));
  }
}

async function recoverRecording(name) {
  try {
    const result = await api("POST", "/api/recover", { name });
    showStatus(`recovered ${result.frames_recovered} frames into ${result.name}`, "ok");
  } catch (error) {
    showStatus(`recovery failed: ${error.detail || error.message}`, "error");
  }
  await loadRecordings();
}

async function openRecording(name, frameIndex) {
  const recording = recordings.find((candidate) => candidate.name === name && !candidate.problem);
  if (!recording) return;
  await editor.flush();
  await editor.open(recording, frameIndex);
  $("recording-title").textContent = name;
  await loadRecordings();
  $("frame-canvas").focus();
}

async function exportLabels(format) {
  try {
    await editor.flush();
    const result = await api("POST", "/api/export", { format, verified_only: $("verified-only").checked });
    const counts = `${result.frame_count} frames, ${result.box_count} boxes`;
    $("export-result").textContent = `${counts} → ${result.folder}`;
  } catch (error) {
    $("export-result").textContent = `export failed: ${error.detail || error.message}`;
  }
}

const listItem = (text) => Object.assign(document.createElement("li"), { textContent: text });

async function importVoc(files) {
  const read = async (file) => ({ name: file.name, xml: await file.text() });
  const xmlFiles = [...files].filter((file) => file.name.toLowerCase().endsWith(".xml"));
  const documents = await Promise.all(xmlFiles.map(read));
  const list = $("import-result");
  list.replaceChildren();
  try {
    const result = await api("POST", "/api/import/voc", { documents });
    list.append(listItem(`imported ${result.imported_frames} frames`));
  } catch (error) {
    const problems = error.data?.problems || [error.detail || error.message];
    list.append(listItem("nothing imported:"), ...problems.map(listItem));
  }
  if (editor.name) await editor.reload();
  await loadRecordings();
}

function toggleHelp(show = $("help").hidden) {
  $("help").hidden = !show;
}

const ACTIONS = {
  newBox: () => { canvas.drawing = true; showStatus("drag a box on the image", "busy"); },
  nextFrame: () => editor.goTo(editor.index + 1, { carry: true }),
  previousFrame: () => editor.goTo(editor.index - 1),
  deleteBox: () => editor.deleteBox(),
  duplicateBox: () => editor.duplicateBox(),
  copyPrevious: () => editor.copyPrevious(),
  verifyNext: () => editor.verifyNext(),
  verifyRange: () => editor.verifyRange(),
  save: async () => { await editor.flush(); showStatus("all changes saved", "ok"); },
  undo: () => editor.undo(),
  redo: () => editor.redo(),
  pickClass: (event) => editor.pickClass(Number(event.key) - 1),
  selectNext: () => {
    const count = editor.current.boxes.length;
    editor.select(count ? (editor.selected + 1) % count : -1);
  },
  nudge: (event) => {
    const step = event.shiftKey ? 10 : 1;
    const directions = { ArrowLeft: [-1, 0], ArrowRight: [1, 0], ArrowUp: [0, -1], ArrowDown: [0, 1] };
    const [dx, dy] = directions[event.key].map((unit) => unit * step);
    if (editor.selected >= 0) editor.nudge(dx, dy);
    else if (dx) editor.goTo(editor.index + Math.sign(dx), { carry: dx > 0 });
  },
  fill: () => editor.serverAction("fill"),
  toggleCarry: () => { editor.carryForward = !editor.carryForward; editor.refresh(); },
  nextUnlabeled: () => editor.nextWhere((frame) => frame.version === 0),
  nextUnverified: () => editor.nextWhere((frame) => !frame.verified),
  preannotate: () => editor.serverAction("preannotate"),
  firstLast: (event) => editor.goTo(event.key === "Home" ? 0 : editor.frameCount - 1),
  zoom: (event) => (event.key === "0" ? canvas.fit() : canvas.zoom(event.key === "-" ? 1 / 1.25 : 1.25)),
  help: () => toggleHelp(),
  escape: () => { toggleHelp(false); canvas.drawing = false; editor.select(-1); },
};

const WITHOUT_RECORDING = new Set(["help", "escape"]);

document.addEventListener("keydown", async (event) => {
  const typing = event.target instanceof HTMLInputElement && event.target.type === "text";
  if (typing) return;
  const binding = bindingFor(event);
  if (binding === null || (!editor.name && !WITHOUT_RECORDING.has(binding.action))) return;
  event.preventDefault();
  try {
    await ACTIONS[binding.action](event);
  } catch (error) {
    showStatus(`${binding.label}: ${error.detail || error.message}`, "error");
  }
});

$("scrubber").addEventListener("input", (event) => editor.goTo(Number(event.target.value)));
$("timeline").addEventListener("click", (event) => {
  const rect = event.target.getBoundingClientRect();
  editor.goTo(Math.floor(((event.clientX - rect.left) / rect.width) * editor.frameCount));
});
$("carry").addEventListener("change", (event) => { editor.carryForward = event.target.checked; });
$("fill-button").addEventListener("click", () => editor.name && ACTIONS.fill());
$("pre-button").addEventListener("click", () => editor.name && ACTIONS.preannotate());
$("help-button").addEventListener("click", () => toggleHelp());
$("help").addEventListener("click", () => toggleHelp(false));
$("conflict-theirs").addEventListener("click", () => editor.resolveConflict(false));
$("conflict-mine").addEventListener("click", () => editor.resolveConflict(true));
$("class-form").addEventListener("submit", (event) => {
  event.preventDefault();
  const name = $("class-name").value.trim();
  const classes = editor.name ? editor.classes : [...$("classes").children].map((item) => item.dataset.name);
  if (name) saveClasses([...classes, name]);
  $("class-name").value = "";
});
for (const button of document.querySelectorAll("[data-export]")) {
  button.addEventListener("click", () => exportLabels(button.dataset.export));
}
for (const input of [$("voc-files"), $("voc-folder")]) {
  input.addEventListener("change", (event) => importVoc(event.target.files));
}
window.addEventListener("beforeunload", (event) => {
  if (editor.pendingSaves > 0) event.preventDefault();
});

fillHelp($("help-keys"));
const start = new URLSearchParams(location.hash.slice(1));
await loadRecordings();
showClasses((await api("GET", "/api/classes")).classes);
if (start.get("recording")) await openRecording(start.get("recording"), Number(start.get("frame") || 0));
window.avilLabeler = { editor, ready: true };

// One open recording: frames, navigation, edits, saving with versions, undo and redo.

import { api, ConflictError, frameUrl, recordingUrl } from "./api.js";
import { EditHistory } from "./history.js";

const PREFETCH_FRAMES = 6;
const copyBoxes = (boxes) => boxes.map((box) => ({ ...box }));
const snapshot = (frame) => ({ boxes: copyBoxes(frame.boxes), verified: frame.verified });
const sameState = (a, b) => JSON.stringify(snapshot(a)) === JSON.stringify(snapshot(b));
const shifted = (box, dx, dy) => ({
  ...box,
  x_min: box.x_min + dx,
  x_max: box.x_max + dx,
  y_min: box.y_min + dy,
  y_max: box.y_max + dy,
});

export class FrameEditor {
  constructor(canvas, ui) {
    this.canvas = canvas;
    this.ui = ui; // showFrame(editor), showStatus(text, kind), showConflict(conflict | null), showSaved()
    this.history = new EditHistory(200);
    this.saving = Promise.resolve();
    this.pendingSaves = 0;
    this.carryForward = true;
    this.classIndex = 0;
    this.selected = -1;
    this.images = new Map();
    this.name = null;
  }

  async open(recording, frameIndex = 0) {
    const data = await api("GET", `${recordingUrl(recording.name)}/annotations`);
    this.name = recording.name;
    this.fileVersion = recording.file_version;
    this.frameCount = data.frame_count;
    this.width = data.width_px;
    this.height = data.height_px;
    this.classes = data.classes;
    this.classIndex = 0;
    this.frames = new Map(Object.entries(data.frames).map(([index, frame]) => [Number(index), frame]));
    this.history.clear();
    this.images.clear();
    this.index = -1;
    this.goTo(Math.min(Math.max(0, frameIndex), this.frameCount - 1));
    if (data.preannotate_on_open && this.frames.size === 0) await this.serverAction("preannotate");
  }

  async reload() {
    const data = await api("GET", `${recordingUrl(this.name)}/annotations`);
    this.classes = data.classes;
    this.frames = new Map(Object.entries(data.frames).map(([index, frame]) => [Number(index), frame]));
    this.refresh();
  }

  frame(index) {
    const never = { frame_index: index, boxes: [], verified: false, version: 0, keyframe: false };
    return this.frames.get(index) || never;
  }

  get current() {
    return this.frame(this.index);
  }

  get className() {
    return this.classes[this.classIndex] || this.classes[0];
  }

  image(index) {
    let image = this.images.get(index);
    if (!image) {
      image = new Image();
      image.src = frameUrl(this.name, index, this.fileVersion);
      this.images.set(index, image);
    }
    return image;
  }

  goTo(index, { carry = false } = {}) {
    if (index < 0 || index >= this.frameCount) return;
    const from = this.index;
    this.index = index;
    this.selected = -1;
    const arrived = this.frame(index);
    if (carry && this.carryForward && arrived.version === 0 && from >= 0) {
      const boxes = this.frame(from).boxes.map((box) => ({ ...box, source: "carried" }));
      if (boxes.length) this.edit(index, boxes, false);
    }
    const image = this.image(index);
    const show = () => {
      if (this.index === index) this.canvas.setFrame(image, this.width, this.height);
    };
    if (image.complete) show();
    else image.addEventListener("load", show, { once: true });
    for (let ahead = 1; ahead <= PREFETCH_FRAMES; ahead += 1) {
      if (index + ahead < this.frameCount) this.image(index + ahead);
    }
    this.refresh();
  }

  refresh() {
    this.canvas.setBoxes(this.current.boxes, this.selected);
    this.ui.showFrame(this);
  }

  // Change a frame's boxes and verified flag: shown at once, saved in order, undoable.
  edit(index, boxes, verified, { record = true } = {}) {
    const before = this.frame(index);
    const keyframe = boxes.some((box) => box.source === "hand");
    const after = { ...before, boxes: copyBoxes(boxes), verified, keyframe };
    this.frames.set(index, after);
    if (record) this.history.record([{ index, before: snapshot(before), after: snapshot(after) }]);
    this.queueSave(index);
    if (index === this.index) this.refresh();
  }

  queueSave(index) {
    this.pendingSaves += 1;
    this.ui.showStatus("saving…", "busy");
    this.saving = this.saving.then(() => this.save(index)).finally(() => {
      this.pendingSaves -= 1;
      if (this.pendingSaves === 0 && !this.conflict) {
        this.ui.showStatus("all changes saved", "ok");
        this.ui.showSaved();
      }
    });
  }

  async save(index) {
    const local = this.frame(index);
    const body = { boxes: local.boxes, verified: local.verified, base_version: local.version };
    try {
      const saved = await api("PUT", `${recordingUrl(this.name)}/frames/${index}`, body);
      const latest = this.frame(index);
      this.frames.set(index, { ...latest, version: saved.version, updated_utc: saved.updated_utc });
      if (index === this.index) this.ui.showFrame(this);
    } catch (error) {
      if (error instanceof ConflictError) {
        this.conflict = { index, mine: local, theirs: error.current };
        this.ui.showConflict(this.conflict);
      } else {
        this.ui.showStatus(`not saved: ${error.detail || error.message}`, "error");
      }
    }
  }

  resolveConflict(keepMine) {
    const { index, mine, theirs } = this.conflict;
    this.conflict = null;
    this.ui.showConflict(null);
    if (keepMine) {
      this.frames.set(index, { ...mine, version: theirs.version });
      this.queueSave(index);
    } else {
      this.frames.set(index, theirs);
    }
    this.refresh();
  }

  // A history entry is a list of frame changes: one for an edit, many for a bulk action.
  undo() {
    const changes = this.history.undo();
    if (changes) this.applyHistory(changes, "before");
  }

  redo() {
    const changes = this.history.redo();
    if (changes) this.applyHistory(changes, "after");
  }

  applyHistory(changes, side) {
    if (changes.length === 1 && changes[0].index !== this.index) this.goTo(changes[0].index);
    for (const change of changes) {
      this.edit(change.index, change[side].boxes, change[side].verified, { record: false });
    }
  }

  addBox(box) {
    const boxes = [...this.current.boxes, { ...box, class_name: this.className, source: "hand" }];
    this.selected = boxes.length - 1;
    this.edit(this.index, boxes, this.current.verified);
  }

  changeBox(boxIndex, box) {
    const boxes = copyBoxes(this.current.boxes);
    boxes[boxIndex] = { ...boxes[boxIndex], ...box, source: "hand" };
    this.selected = boxIndex;
    this.edit(this.index, boxes, this.current.verified);
  }

  deleteBox() {
    if (this.selected < 0) return;
    const boxes = this.current.boxes.filter((_, index) => index !== this.selected);
    this.selected = -1;
    this.edit(this.index, boxes, this.current.verified);
  }

  duplicateBox() {
    const box = this.current.boxes[this.selected];
    if (!box) return;
    const shift = Math.min(10, this.width - box.x_max, this.height - box.y_max);
    this.addBox(shifted(box, shift, shift));
  }

  copyPrevious() {
    if (this.index === 0) return;
    const boxes = this.frame(this.index - 1).boxes.map((box) => ({ ...box, source: "carried" }));
    this.edit(this.index, [...this.current.boxes, ...boxes], this.current.verified);
  }

  nudge(dx, dy) {
    const box = this.current.boxes[this.selected];
    if (!box) return;
    const x = Math.min(this.width - box.x_max, Math.max(-box.x_min, dx));
    const y = Math.min(this.height - box.y_max, Math.max(-box.y_min, dy));
    this.changeBox(this.selected, shifted(box, x, y));
  }

  pickClass(classIndex) {
    if (classIndex >= this.classes.length) return;
    this.classIndex = classIndex;
    const box = this.current.boxes[this.selected];
    if (box) this.changeBox(this.selected, { class_name: this.className });
    else this.refresh();
  }

  select(boxIndex) {
    this.selected = boxIndex;
    this.refresh();
  }

  verifyNext() {
    const verified = !this.current.verified;
    this.edit(this.index, this.current.boxes, verified);
    if (verified) this.goTo(this.index + 1, { carry: true });
  }

  verifyRange() {
    let first = 0;
    while (first < this.index && this.frame(first).verified) first += 1;
    return this.serverAction("verify", { first, last: this.index });
  }

  // A bulk action done by the server (verify a range, fill, pre-annotate), undoable as one.
  async serverAction(action, body = {}) {
    await this.flush();
    const before = new Map(this.frames);
    this.pendingSaves += 1;
    let result;
    try {
      result = await api("POST", `${recordingUrl(this.name)}/${action}`, body);
      await this.reload();
    } finally {
      this.pendingSaves -= 1;
    }
    const changes = [];
    for (const [index, after] of this.frames) {
      const old = before.get(index) || this.frame(-1);
      if (!sameState(old, after)) changes.push({ index, before: snapshot(old), after: snapshot(after) });
    }
    if (changes.length) this.history.record(changes);
    this.ui.showSaved();
    this.ui.showStatus(`${action}: ${result.frames_changed} frames changed`, "ok");
  }

  nextWhere(predicate) {
    for (let index = this.index + 1; index < this.frameCount; index += 1) {
      if (predicate(this.frame(index))) return this.goTo(index);
    }
    this.ui.showStatus("no such frame after this one", "ok");
  }

  flush() {
    return this.saving;
  }
}

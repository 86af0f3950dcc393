// The frame view: the image and its boxes on a canvas, with zoom, pan, and mouse editing.
// Boxes are in image pixels ({x_min, y_min, x_max, y_max}, max exclusive); the view maps
// image pixels to canvas pixels as canvas = image * scale + offset.

const HANDLE_PX = 7;
const MIN_BOX_PX = 2;
const SOURCE_STYLE = {
  hand: { color: "#2ecc40", dash: [] },
  pre: { color: "#1e90ff", dash: [6, 4] },
  interpolated: { color: "#ff9f1a", dash: [4, 3] },
  carried: { color: "#ff9f1a", dash: [2, 3] },
  imported: { color: "#b86bff", dash: [] },
};

export class FrameCanvas {
  constructor(canvas, callbacks) {
    this.canvas = canvas;
    this.context = canvas.getContext("2d");
    this.callbacks = callbacks; // onDrawn(box), onChanged(index, box), onSelected(index)
    this.image = null;
    this.width = 1;
    this.height = 1;
    this.boxes = [];
    this.selected = -1;
    this.drawing = false; // "w" pressed: the next drag draws
    this.drag = null;
    this.view = { scale: 1, offsetX: 0, offsetY: 0 };
    canvas.addEventListener("mousedown", (event) => this.mouseDown(event));
    window.addEventListener("mousemove", (event) => this.mouseMove(event));
    window.addEventListener("mouseup", (event) => this.mouseUp(event));
    canvas.addEventListener("wheel", (event) => this.wheel(event), { passive: false });
    canvas.addEventListener("contextmenu", (event) => event.preventDefault());
    new ResizeObserver(() => this.resize()).observe(canvas.parentElement);
  }

  setFrame(image, width, height) {
    const sizeChanged = width !== this.width || height !== this.height;
    this.image = image;
    this.width = width;
    this.height = height;
    if (sizeChanged) this.fit();
    this.draw();
  }

  setBoxes(boxes, selected) {
    this.boxes = boxes;
    this.selected = selected;
    this.draw();
  }

  resize() {
    const area = this.canvas.parentElement.getBoundingClientRect();
    this.canvas.width = Math.max(1, Math.floor(area.width));
    this.canvas.height = Math.max(1, Math.floor(area.height));
    this.fit();
  }

  fit() {
    const scale = Math.min(this.canvas.width / this.width, this.canvas.height / this.height);
    this.view = {
      scale,
      offsetX: (this.canvas.width - this.width * scale) / 2,
      offsetY: (this.canvas.height - this.height * scale) / 2,
    };
    this.draw();
  }

  zoom(factor, canvasX = this.canvas.width / 2, canvasY = this.canvas.height / 2) {
    const { scale, offsetX, offsetY } = this.view;
    const newScale = Math.min(40, Math.max(0.1, scale * factor));
    this.view = {
      scale: newScale,
      offsetX: canvasX - ((canvasX - offsetX) * newScale) / scale,
      offsetY: canvasY - ((canvasY - offsetY) * newScale) / scale,
    };
    this.draw();
  }

  toImage(event) {
    const rect = this.canvas.getBoundingClientRect();
    const canvasX = ((event.clientX - rect.left) * this.canvas.width) / rect.width;
    const canvasY = ((event.clientY - rect.top) * this.canvas.height) / rect.height;
    return {
      canvasX,
      canvasY,
      x: (canvasX - this.view.offsetX) / this.view.scale,
      y: (canvasY - this.view.offsetY) / this.view.scale,
    };
  }

  clamp(box) {
    const clampX = (value) => Math.min(this.width, Math.max(0, value));
    const clampY = (value) => Math.min(this.height, Math.max(0, value));
    const round = (value) => Math.round(value * 100) / 100;
    return {
      ...box,
      x_min: round(clampX(Math.min(box.x_min, box.x_max))),
      x_max: round(clampX(Math.max(box.x_min, box.x_max))),
      y_min: round(clampY(Math.min(box.y_min, box.y_max))),
      y_max: round(clampY(Math.max(box.y_min, box.y_max))),
    };
  }

  hit(point) {
    const tolerance = HANDLE_PX / this.view.scale;
    if (this.selected >= 0) {
      const box = this.boxes[this.selected];
      const near = (a, b) => Math.abs(a - b) <= tolerance;
      const handle = {
        left: near(point.x, box.x_min),
        right: near(point.x, box.x_max),
        top: near(point.y, box.y_min),
        bottom: near(point.y, box.y_max),
      };
      const inY = point.y >= box.y_min - tolerance && point.y <= box.y_max + tolerance;
      const inX = point.x >= box.x_min - tolerance && point.x <= box.x_max + tolerance;
      if ((handle.left || handle.right) && inY) return { index: this.selected, handle };
      if ((handle.top || handle.bottom) && inX) return { index: this.selected, handle };
    }
    for (let index = this.boxes.length - 1; index >= 0; index -= 1) {
      const box = this.boxes[index];
      const inside = point.x >= box.x_min && point.x <= box.x_max;
      if (inside && point.y >= box.y_min && point.y <= box.y_max) return { index, handle: null };
    }
    return null;
  }

  mouseDown(event) {
    const point = this.toImage(event);
    if (event.button === 2 || event.button === 1 || event.altKey) {
      this.drag = { kind: "pan", start: point, view: { ...this.view } };
      return;
    }
    if (event.button !== 0) return;
    event.preventDefault();
    const hit = this.drawing ? null : this.hit(point);
    if (hit === null) {
      this.drag = { kind: "draw", start: point, box: null };
      return;
    }
    this.callbacks.onSelected(hit.index);
    this.drag = {
      kind: hit.handle ? "resize" : "move",
      index: hit.index,
      handle: hit.handle,
      start: point,
      original: { ...this.boxes[hit.index] },
      box: null,
    };
  }

  mouseMove(event) {
    if (this.drag === null) {
      if (event.target === this.canvas) {
        const overBox = !this.drawing && this.hit(this.toImage(event)) !== null;
        this.canvas.style.cursor = overBox ? "move" : "crosshair";
      }
      return;
    }
    const point = this.toImage(event);
    const drag = this.drag;
    const dx = point.x - drag.start.x;
    const dy = point.y - drag.start.y;
    if (drag.kind === "pan") {
      this.view = {
        ...drag.view,
        offsetX: drag.view.offsetX + point.canvasX - drag.start.canvasX,
        offsetY: drag.view.offsetY + point.canvasY - drag.start.canvasY,
      };
    } else if (drag.kind === "draw") {
      drag.box = this.clamp({ x_min: drag.start.x, y_min: drag.start.y, x_max: point.x, y_max: point.y });
    } else if (drag.kind === "move") {
      const o = drag.original;
      const shiftX = Math.min(this.width - o.x_max, Math.max(-o.x_min, dx));
      const shiftY = Math.min(this.height - o.y_max, Math.max(-o.y_min, dy));
      drag.box = this.clamp({
        ...o,
        x_min: o.x_min + shiftX,
        x_max: o.x_max + shiftX,
        y_min: o.y_min + shiftY,
        y_max: o.y_max + shiftY,
      });
    } else {
      const o = drag.original;
      const h = drag.handle;
      drag.box = this.clamp({
        ...o,
        x_min: h.left ? o.x_min + dx : o.x_min,
        x_max: h.right ? o.x_max + dx : o.x_max,
        y_min: h.top ? o.y_min + dy : o.y_min,
        y_max: h.bottom ? o.y_max + dy : o.y_max,
      });
    }
    this.draw();
  }

  mouseUp() {
    const drag = this.drag;
    this.drag = null;
    if (drag === null || drag.kind === "pan" || drag.box === null) return;
    const box = drag.box;
    if (box.x_max - box.x_min < MIN_BOX_PX || box.y_max - box.y_min < MIN_BOX_PX) {
      this.draw();
      return;
    }
    if (drag.kind === "draw") {
      this.drawing = false;
      this.callbacks.onDrawn(box);
    } else {
      this.callbacks.onChanged(drag.index, box);
    }
  }

  wheel(event) {
    event.preventDefault();
    const point = this.toImage(event);
    this.zoom(event.deltaY < 0 ? 1.2 : 1 / 1.2, point.canvasX, point.canvasY);
  }

  draw() {
    const context = this.context;
    const { scale, offsetX, offsetY } = this.view;
    context.setTransform(1, 0, 0, 1, 0, 0);
    context.fillStyle = "#202124";
    context.fillRect(0, 0, this.canvas.width, this.canvas.height);
    context.setTransform(scale, 0, 0, scale, offsetX, offsetY);
    context.imageSmoothingEnabled = scale < 2;
    if (this.image) context.drawImage(this.image, 0, 0, this.width, this.height);
    const drag = this.drag;
    const shown = this.boxes.map((box, index) => (drag?.index === index && drag.box ? drag.box : box));
    if (drag?.kind === "draw" && drag.box) shown.push({ ...drag.box, source: "hand" });
    shown.forEach((box, index) => this.drawBox(box, index === this.selected));
    context.setTransform(1, 0, 0, 1, 0, 0);
  }

  drawBox(box, selected) {
    const context = this.context;
    const style = SOURCE_STYLE[box.source] || SOURCE_STYLE.hand;
    const lineWidth = (selected ? 3 : 2) / this.view.scale;
    context.lineWidth = lineWidth;
    context.strokeStyle = selected ? "#ffffff" : style.color;
    context.setLineDash(style.dash.map((value) => value / this.view.scale));
    context.strokeRect(box.x_min, box.y_min, box.x_max - box.x_min, box.y_max - box.y_min);
    context.setLineDash([]);
    if (box.class_name) {
      const fontPx = 12 / this.view.scale;
      context.font = `${fontPx}px sans-serif`;
      context.fillStyle = style.color;
      const label = `${box.class_name} · ${box.source}`;
      context.fillText(label, box.x_min + 2 / this.view.scale, box.y_min - 3 / this.view.scale);
    }
    if (selected) {
      const size = HANDLE_PX / this.view.scale;
      context.fillStyle = "#ffffff";
      for (const x of [box.x_min, box.x_max]) {
        for (const y of [box.y_min, box.y_max]) context.fillRect(x - size / 2, y - size / 2, size, size);
      }
    }
  }
}

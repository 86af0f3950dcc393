// The keyboard workflow: one table drives both the key handling and the help overlay.

export const KEY_BINDINGS = [
  { label: "w", key: "w", action: "newBox", help: "new box: drag it on the image (dragging on empty image also draws)" },
  { label: "d", key: "d", action: "nextFrame", help: "next frame (boxes carry forward when it is unlabeled and carry-forward is on)" },
  { label: "a", key: "a", action: "previousFrame", help: "previous frame" },
  { label: "Del", key: "Delete", action: "deleteBox", help: "delete the selected box" },
  { label: "Backspace", key: "Backspace", action: "deleteBox", help: "delete the selected box" },
  { label: "Ctrl+D", key: "d", ctrl: true, action: "duplicateBox", help: "duplicate the selected box" },
  { label: "Ctrl+V", key: "v", ctrl: true, action: "copyPrevious", help: "copy the previous frame's boxes" },
  { label: "Space", key: " ", action: "verifyNext", help: "mark the frame verified (toggle) and go to the next frame" },
  { label: "Shift+Space", key: " ", shift: true, action: "verifyRange", help: "verify every frame from the first unverified one up to this one" },
  { label: "Ctrl+S", key: "s", ctrl: true, action: "save", help: "save now (saving is automatic anyway)" },
  { label: "Ctrl+Z", key: "z", ctrl: true, action: "undo", help: "undo" },
  { label: "Ctrl+Y", key: "y", ctrl: true, action: "redo", help: "redo" },
  { label: "Ctrl+Shift+Z", key: "z", ctrl: true, shift: true, action: "redo", help: "redo" },
  { label: "1 … 9", key: "digit", action: "pickClass", help: "pick the class (and give it to the selected box)" },
  { label: "Tab", key: "Tab", action: "selectNext", help: "select the next box" },
  { label: "← ↑ → ↓", key: "arrow", action: "nudge", help: "move the selected box 1 px (Shift: 10 px); no box selected: ←/→ change frame" },
  { label: "f", key: "f", action: "fill", help: "fill: interpolate between keyframes (hand-made frames), carry the last one forward" },
  { label: "c", key: "c", action: "toggleCarry", help: "carry-forward on/off" },
  { label: "n", key: "n", action: "nextUnlabeled", help: "jump to the next unlabeled frame" },
  { label: "u", key: "u", action: "nextUnverified", help: "jump to the next unverified frame" },
  { label: "p", key: "p", action: "preannotate", help: "pre-annotate unlabeled frames from the simulation's ground truth" },
  { label: "Home / End", key: "HomeEnd", action: "firstLast", help: "first / last frame" },
  { label: "+ / − / 0", key: "zoom", action: "zoom", help: "zoom in / out / fit (wheel zooms, right-drag or Alt+drag pans)" },
  { label: "?", key: "?", action: "help", help: "show or hide this help" },
  { label: "Esc", key: "Escape", action: "escape", help: "close help, cancel drawing, deselect" },
];

function matches(binding, event) {
  const ctrl = event.ctrlKey || event.metaKey;
  if (binding.key === "digit") return !ctrl && /^[1-9]$/.test(event.key);
  if (binding.key === "arrow") return !ctrl && event.key.startsWith("Arrow");
  if (binding.key === "HomeEnd") return event.key === "Home" || event.key === "End";
  if (binding.key === "zoom") return !ctrl && ["+", "=", "-", "0"].includes(event.key);
  if (binding.key === "?") return event.key === "?";
  const key = event.key.length === 1 ? event.key.toLowerCase() : event.key;
  const shiftMatters = binding.key === " " || binding.ctrl;
  return (
    key === binding.key &&
    Boolean(binding.ctrl) === ctrl &&
    (!shiftMatters || Boolean(binding.shift) === event.shiftKey)
  );
}

export function bindingFor(event) {
  return KEY_BINDINGS.find((binding) => matches(binding, event)) || null;
}

export function fillHelp(table) {
  for (const binding of KEY_BINDINGS) {
    const row = table.insertRow();
    const key = document.createElement("kbd");
    key.textContent = binding.label;
    row.insertCell().append(key);
    row.insertCell().textContent = binding.help;
  }
}

// Runs bench/report/tsplot.js under node with a minimal fake DOM and canvas, then plays mouse events.
// Usage: node tsplot_harness.js DATA.json SCRIPT.js ACTIONS.json; prints one JSON line per action.
// An action is {"hover": X} (pixels from the left of a panel), {"drag": [X0, X1]} or {"dblclick": true};
// the output of each is {"lines": points drawn per panel (base canvas), "read": read-out text per panel}.
"use strict";
const fs = require("fs");
const vm = require("vm");
const [data, script, actions] = process.argv.slice(2).map((p) => fs.readFileSync(p, "utf8"));
const WIDTH = 1000;

function context() {
  const calls = {lineTo: 0};
  const noop = () => undefined;
  return new Proxy({calls}, {
    get(target, name) {
      if (name in target) { return target[name]; }
      if (name === "lineTo") { return () => { calls.lineTo += 1; }; }
      if (name === "measureText") { return (text) => ({width: 6 * String(text).length}); }
      if (name === "createPattern") { return () => ({pattern: true}); }
      return noop;
    },
    set(target, name, value) { target[name] = value; return true; },
  });
}

function element(tag) {
  const handlers = {};
  const el = {
    tag, children: [], style: {}, className: "", textContent: "", clientWidth: WIDTH, width: 0, height: 0,
    appendChild(child) { this.children.push(child); return child; },
    setAttribute(name, value) { this.attributes = {...this.attributes, [name]: String(value)}; },
    addEventListener(kind, fn) { handlers[kind] = fn; },
    fire(kind, event) { if (handlers[kind]) { handlers[kind](event); } },
    getBoundingClientRect() { return {left: 0, top: 0}; },
  };
  if (tag === "canvas") {
    el.getContext = () => { el.ctx = el.ctx || context(); return el.ctx; };
    const resize = {set(v) { el._w = v; if (el.ctx) { el.ctx.calls.lineTo = 0; } }, get() { return el._w; }};
    Object.defineProperty(el, "width", resize);   // as in a browser, resizing a canvas clears it
  }
  return el;
}

const root = element("div");
const windowHandlers = {};
const sandbox = {
  JSON, Math, String, Infinity, NaN, isNaN, isFinite,
  document: {
    getElementById: (id) => (id === "tsplot-data" ? {textContent: data} : id === "tsplot" ? root : null),
    createElement: element,
  },
  window: {devicePixelRatio: 1, addEventListener(kind, fn) { windowHandlers[kind] = fn; }},
};
vm.runInNewContext(script, sandbox, {filename: "tsplot.js"});

const boxes = root.children;
function state() {
  return {
    lines: boxes.map((box) => box.children[0].ctx.calls.lineTo),
    read: boxes.map((box) => box.children[2].textContent),
  };
}
for (const action of JSON.parse(actions)) {
  const over = boxes[0].children[1];
  if ("hover" in action) {
    over.fire("mousemove", {clientX: action.hover});
  } else if ("drag" in action) {
    over.fire("mousedown", {clientX: action.drag[0], preventDefault() {}});
    over.fire("mousemove", {clientX: action.drag[1]});
    windowHandlers.mouseup({});
  } else if ("dblclick" in action) {
    over.fire("dblclick", {});
  }
  console.log(JSON.stringify(state()));
}

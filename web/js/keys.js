// The keyboard shortcuts (the `?` overlay lists them); they call the panels' actions.
import { choosePatch, fire, stepMotion, toggleHold } from "./panels/inject.js";
import { baseLock, estop, teleop } from "./panels/status.js";

const $ = (id) => document.getElementById(id);

export function help(show) { $("help").classList.toggle("hidden", show === undefined ? undefined : !show); }

export function initKeys() {
  $("btn-help").onclick = () => help();
  $("help").onclick = (ev) => { if (ev.target === $("help")) help(false); };
  document.addEventListener("keydown", (ev) => {
    if (["INPUT", "SELECT", "TEXTAREA"].includes(document.activeElement.tagName) && ev.key !== "Escape") return;
    const k = ev.key;
    const helpOpen = !$("help").classList.contains("hidden");
    if (k === "?") { help(); ev.preventDefault(); return; }
    if (helpOpen && k === "Escape") { help(false); ev.preventDefault(); return; }
    if (k === "Escape" || k === "e" || k === "E") estop();
    else if (k === "i" || k === "I") fire();
    else if (k === "h" || k === "H") toggleHold();
    else if (k === "t" || k === "T") teleop();
    else if (k === "b" || k === "B") baseLock();
    else if (k === "1" || k === "2" || k === "3") choosePatch(+k - 1);
    else if (k === "[" || k === "]") stepMotion(k === "]" ? 1 : -1);
    else if (k === "r" || k === "R") $("btn-record").click();
    else if (k === "w" || k === "W") $("btn-wrong").click();
    else if ((k === "z" || k === "Z") && (ev.ctrlKey || ev.metaKey)) $("btn-undo").click();
    else return;
    ev.preventDefault();
  });
}

"""Draw orientkit's demo picture from the samples tools/demo_report.py wrote.

    .venv/bin/python tools/demo_plot.py [--paths build/demo/paths.json]
        [--out build/demo/orientkit_demo.png] [--copy-to docs/orientkit_demo.png]

For the aircraft (the textbook's §2.2.1 keys) and the spinner (quaternion keys in opposite
hemispheres), one globe per method shows the path of the nose (local +Y) on the unit sphere, in
orthographic projection, with a dot on every whole frame (dots bunch up where the motion is
slow); the aircraft's globes also show its right wing tip (local +X), which carries the roll
about the nose. Below each row of globes, the angular speed over the frames. The last row shows
the tip bone of the pose-bone chain: its angular speed and how much its angular velocity changes
from one frame to the next (spikes at the keys are abrupt turns). Nothing is computed here beyond
drawing: every number comes from paths.json.
"""

import argparse
import json
import shutil
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.gridspec import GridSpec  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
STYLE = {
    "ORIGINAL": {"color": "0.15", "lw": 2.6, "ls": "-", "label": "Blender per-channel (keys)"},
    "SLERP": {"color": "tab:blue", "lw": 2.2, "ls": "-", "label": "SLERP"},
    "SQUAD": {"color": "tab:orange", "lw": 1.6, "ls": (0, (5, 3)), "label": "SQUAD"},
    "NLERP": {"color": "tab:green", "lw": 1.6, "ls": "-", "label": "NLERP"},
    "EULER": {"color": "tab:red", "lw": 1.6, "ls": (0, (2, 2)), "label": "EULER (angles)"},
    "AXIS_ANGLE": {"color": "tab:purple", "lw": 1.6, "ls": "-", "label": "AXIS_ANGLE"},
    "EXPMAP": {"color": "tab:brown", "lw": 1.6, "ls": (0, (6, 2, 1, 2)), "label": "EXPMAP"},
}


def style_of(variant):
    """The line style of a variant; a bake method without one here gets a plain line."""
    return STYLE.get(variant, {"color": None, "lw": 1.6, "ls": "-", "label": variant})


# View directions (toward the viewer) and screen-up hints of the globes.
VIEWS = {
    "aircraft": ((0.55, 0.8, -0.12), (0.0, 0.0, 1.0)),
    "spinner": ((0.0, 0.0, 1.0), (0.0, 1.0, 0.0)),
}
VIEW_NAMES = {"aircraft": "oblique view", "spinner": "seen from +Z"}


def parse_args():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--paths", type=Path, default=ROOT / "build" / "demo" / "paths.json")
    parser.add_argument("--out", type=Path, default=ROOT / "build" / "demo" / "orientkit_demo.png")
    parser.add_argument("--copy-to", type=Path, action="append", default=[], help="also copy here")
    parser.add_argument("--dpi", type=int, default=100)
    return parser.parse_args()


class Globe:
    """Orthographic projection of the unit sphere seen from `view` (unit vector toward the
    viewer), screen up as close to `up` as possible."""

    def __init__(self, view, up):
        self.view = np.asarray(view, dtype=float) / np.linalg.norm(view)
        right = np.cross(np.asarray(up, dtype=float), self.view)
        self.right = right / np.linalg.norm(right)
        self.up = np.cross(self.view, self.right)

    def project(self, points):
        points = np.atleast_2d(points)
        return points @ self.right, points @ self.up, points @ self.view

    def draw_grid(self, ax):
        ax.add_patch(plt.Circle((0, 0), 1.0, fill=True, fc="0.97", ec="0.55", lw=1.0, zorder=0))
        t = np.linspace(0, 2 * np.pi, 241)
        circles = []
        for lat in np.radians(np.arange(-60, 61, 30)):
            circles.append(
                np.stack(
                    [
                        np.cos(lat) * np.cos(t),
                        np.cos(lat) * np.sin(t),
                        np.full_like(t, np.sin(lat)),
                    ],
                    1,
                )
            )
        for lon in np.radians(np.arange(0, 180, 30)):
            circles.append(
                np.stack([np.cos(lon) * np.cos(t), np.sin(lon) * np.cos(t), np.sin(t)], 1)
            )
        for i, circle in enumerate(circles):
            x, y, depth = self.project(circle)
            front = np.where(depth >= 0, y, np.nan)
            # The equator (index 2) and the x = 0 meridian (index 8) are darker references.
            strong = i in (2, 8)
            ax.plot(
                x, front, color="0.6" if strong else "0.82", lw=0.9 if strong else 0.6, zorder=1
            )
        for name, axis in (("x", (1, 0, 0)), ("y", (0, 1, 0)), ("z", (0, 0, 1))):
            x, y, depth = self.project(np.array(axis, dtype=float))
            style = {"color": "0.35"} if depth[0] >= 0 else {"color": "0.7", "style": "italic"}
            ax.plot([0, x[0]], [0, y[0]], color=style["color"], lw=0.7, zorder=1)
            ax.text(
                1.1 * x[0],
                1.1 * y[0],
                "+" + name,
                ha="center",
                va="center",
                fontsize=9,
                clip_on=True,
                **style,
            )

    def draw_path(self, ax, points, frame_index, color, lw, ls="-", dots=True, zorder=3):
        x, y, depth = self.project(points)
        back = depth < 0
        ax.plot(
            np.where(back, np.nan, x),
            np.where(back, np.nan, y),
            color=color,
            lw=lw,
            ls=ls,
            zorder=zorder,
        )
        ax.plot(
            np.where(back, x, np.nan),
            np.where(back, y, np.nan),
            color=color,
            lw=lw * 0.6,
            ls=":",
            alpha=0.6,
            zorder=zorder,
        )
        if dots:
            ax.plot(x[frame_index], y[frame_index], "o", ms=2.6, color=color, zorder=zorder + 1)
        ax.plot(x[0], y[0], "o", ms=7, mfc="white", mec=color, mew=1.6, zorder=zorder + 2)
        ax.plot(x[-1], y[-1], "s", ms=6.5, color=color, zorder=zorder + 2)
        # Direction of travel: an arrow over the last stretch of the path.
        k = max(len(x) - 9, 1)
        ax.annotate(
            "",
            xy=(x[-1], y[-1]),
            xytext=(x[k], y[k]),
            arrowprops={"arrowstyle": "-|>", "color": color, "lw": lw * 0.7},
            zorder=zorder + 1,
        )


def globe_row(axes, data, kind):
    entry = data["objects"][kind]
    times = np.asarray(data["times"])
    frame_index = np.flatnonzero(np.isclose(times, np.round(times)))
    globe = Globe(*VIEWS[kind])
    reference = np.asarray(entry["methods"]["SLERP"]["nose"])
    traces = ("nose", "wing") if kind == "aircraft" else ("nose",)
    for ax, (variant, m) in zip(axes, entry["methods"].items(), strict=True):
        globe.draw_grid(ax)
        style = style_of(variant)
        if variant != "SLERP":
            globe.draw_path(
                ax, reference, frame_index, "0.55", 1.0, ls=(0, (3, 2)), dots=False, zorder=2
            )
        for trace in traces:
            points = np.asarray(m[trace])
            lw = 2.4 if trace == "nose" else 1.3
            globe.draw_path(ax, points, frame_index, style["color"], lw)
            if len(traces) > 1:
                x, y, _ = globe.project(points[-1])
                ax.text(
                    x[0] - 0.1,
                    y[0],
                    "nose" if trace == "nose" else "wing tip",
                    ha="right",
                    va="center",
                    fontsize=8.5,
                    color=style["color"],
                )
        ax.set_xlim(-1.2, 1.2)
        ax.set_ylim(-1.2, 1.2)
        ax.set_aspect("equal")
        ax.axis("off")
        off = f", {m['off_slerp_deg']:.1f}° off slerp" if "off_slerp_deg" in m else ""
        ax.set_title(
            f"{style['label']}\nturns {m['total_turn_deg']:.1f}°{off}\n"
            f"{m['min_frame_speed']:.2f}–{m['max_frame_speed']:.2f}°/frame",
            fontsize=10,
            color=style["color"] if variant != "ORIGINAL" else "black",
        )


def speed_panel(ax, data, kind, variants=None, title=None):
    entry = data["objects"][kind]
    top = 0.0
    for variant, m in entry["methods"].items():
        if variants is not None and variant not in variants:
            continue
        style = style_of(variant)
        ax.plot(
            m["speed_times"],
            m["speed"],
            color=style["color"],
            lw=style["lw"],
            ls=style["ls"],
            label=style["label"],
        )
        top = max(top, max(m["speed"]))
    keys(ax, data, entry)
    ax.set_ylim(0, 1.12 * top)
    ax.set_ylabel("angular speed (°/frame)")
    ax.set_title(title or entry["title"], fontsize=11, loc="left")


def keys(ax, data, entry):
    for frame in entry["key_frames"]:
        ax.axvline(frame, color="0.45", lw=1.0, ls=":", zorder=0)
    ax.set_xlim(data["frame_start"], data["frame_end"])
    ax.set_xticks(range(data["frame_start"], data["frame_end"] + 1, 2))
    ax.set_xlabel("frame (dotted lines: keys)")
    ax.grid(True, color="0.9")


def row_label(fig, axes, text):
    """A bold label in the left margin, centred on a row of axes."""
    boxes = [ax.get_position() for ax in axes]
    y = (min(b.y0 for b in boxes) + max(b.y1 for b in boxes)) / 2
    fig.text(
        0.012, y, text, rotation=90, ha="center", va="center", fontsize=12.5, fontweight="bold"
    )


def fmt(angles):
    return "(" + ", ".join(f"{x:.1f}" for x in angles) + ")"


def main():
    args = parse_args()
    data = json.loads(args.paths.read_text(encoding="utf-8"))
    methods = data["objects"]["aircraft"]["methods"]
    ncols = len(methods)
    fig = plt.figure(figsize=(2.75 * ncols, 21.0))
    gs = GridSpec(
        7,
        ncols,
        figure=fig,
        height_ratios=[3.4, 2.0, 0.12, 3.4, 2.0, 0.12, 2.4],
        hspace=0.38,
        wspace=0.08,
        top=0.885,
        bottom=0.035,
        left=0.045,
        right=0.99,
    )
    fig.suptitle(
        f"orientkit demo (Blender {data['blender']}): rotation keys as Blender interpolates "
        f"them and as orientkit bakes them, frames {data['frame_start']}–{data['frame_end']}",
        fontsize=16,
        fontweight="bold",
        y=0.988,
    )
    fig.text(
        0.5,
        0.962,
        "Globes: path of the nose (local +Y, solid line) on the unit sphere, orthographic "
        "projection; a dot on every whole frame (dots bunch up where the motion is slow); "
        "○ first frame, ■ last frame;\ngrey dashes: the slerp path; aircraft also: the right "
        "wing tip (local +X, thin line), which shows the roll about the nose. Every key is LINEAR "
        "(no Bezier easing). Angular speed: the angle\nbetween orientations Blender evaluates "
        f"1/{data['subframes']} frame apart, per frame. Constant for SLERP; Blender's "
        "per-channel curves speed up and slow down.",
        ha="center",
        va="top",
        fontsize=11,
    )
    handles = [
        plt.Line2D([], [], color=style_of(v)["color"], lw=style_of(v)["lw"], ls=style_of(v)["ls"])
        for v in methods
    ]
    fig.legend(
        handles,
        [style_of(v)["label"] for v in methods],
        loc="upper center",
        ncol=len(methods),
        fontsize=11,
        frameon=False,
        bbox_to_anchor=(0.5, 0.918),
    )

    # Aircraft
    globes = [fig.add_subplot(gs[0, c]) for c in range(ncols)]
    globe_row(globes, data, "aircraft")
    row_label(fig, globes, "Aircraft: nose paths")
    air = data["objects"]["aircraft"]
    half = {v: air["methods"][v]["halfway_fixed_xyz_deg"] for v in ("ORIGINAL", "SLERP")}
    ax = fig.add_subplot(gs[1, :])
    speed_panel(
        ax,
        data,
        "aircraft",
        title=air["title"]
        + f"; halfway (frame {air['halfway_frame']:g}) in fixed xyz°: slerp {fmt(half['SLERP'])}, "
        f"Blender's Euler curves {fmt(half['ORIGINAL'])}",
    )
    slerp = air["methods"]["SLERP"]
    i = int(np.argmax(slerp["speed"]))
    middle = air["key0_fixed_xyz_deg"][1]
    locked = (
        f", which is at gimbal lock (Y = {middle:.0f}°)" if abs(abs(middle) - 90) < 1e-6 else ""
    )
    ax.annotate(
        f"baked keys, evaluated between frames {data['frame_start']} and "
        f"{data['frame_start'] + 1}: Blender interpolates the\nEuler channels next to the "
        f"first key{locked}; from whole frame to whole frame: "
        f"{slerp['min_frame_speed']:.3f}–{slerp['max_frame_speed']:.3f}°/frame",
        xy=(slerp["speed_times"][i], slerp["speed"][i]),
        xytext=(data["frame_start"] + 2.2, 0.2 * max(slerp["speed"])),
        fontsize=9.5,
        arrowprops={"arrowstyle": "->", "color": "0.3"},
        bbox={"fc": "white", "ec": "0.8", "alpha": 0.9},
    )

    # Spinner
    globes = [fig.add_subplot(gs[3, c]) for c in range(ncols)]
    globe_row(globes, data, "spinner")
    row_label(fig, globes, "Spinner: nose paths")
    spin = data["objects"]["spinner"]
    ax = fig.add_subplot(gs[4, :])
    speed_panel(
        ax,
        data,
        "spinner",
        title=spin["title"] + f"; key dot product {spin['key_dot']:.2f}: Blender's channels "
        f"pass through |q| = {spin['min_channel_norm']:.2f} and turn "
        f"{spin['methods']['ORIGINAL']['total_turn_deg']:.0f}°, slerp "
        f"{spin['methods']['SLERP']['total_turn_deg']:.0f}°",
    )

    # Tail
    tail = data["objects"]["tail"]
    bottom = gs[6, :].subgridspec(1, 2, wspace=0.16)
    ax = fig.add_subplot(bottom[0])
    speed_panel(ax, data, "tail", variants=tail["methods"].keys(), title=tail["title"])
    ax2 = fig.add_subplot(bottom[1])
    top = 0.0
    for variant, m in tail["methods"].items():
        style = style_of(variant)
        ax2.plot(
            m["velocity_change_frames"],
            m["velocity_change"],
            marker="o",
            ms=3.5,
            color=style["color"],
            lw=style["lw"] * 0.8,
            ls=style["ls"],
            label=f"{style['label']}: {m['velocity_jump_at_keys']:.0f} at keys, "
            f"≤ {m['velocity_jump_elsewhere']:.0f} elsewhere",
        )
        top = max(top, max(m["velocity_change"]))
    keys(ax2, data, tail)
    ax2.set_ylim(0, 1.55 * top)
    ax2.set_ylabel("change of angular velocity\n(°/frame, frame to frame)")
    ax2.set_title(
        "Tail tip: abrupt turns at the keys (Blender, SLERP) vs. smooth through them (SQUAD)",
        fontsize=11,
        loc="left",
    )
    ax2.legend(fontsize=9.5, loc="upper center", ncol=1, framealpha=0.95)

    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=args.dpi)
    plt.close(fig)
    print(f"wrote {args.out}")
    for target in args.copy_to:
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(args.out, target)
        print(f"copied to {target}")


if __name__ == "__main__":
    main()

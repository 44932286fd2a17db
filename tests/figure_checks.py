"""What a reader needs from a figure, checked on the matplotlib Figure itself: every axis that
shows data labelled with a unit, every legend's entries distinct, titles naming the sensor and
the case (docs/checks.md, "Figures and report.html")."""

from __future__ import annotations

import re

_UNIT = re.compile(r"\(([^()]*(\([^()]*\))?[^()]*)\)")  # "amplitude (m/s$^2$)", "severity (-)"


def _has_data(ax):
    return bool(ax.lines or ax.images or ax.collections or ax.patches)


def _is_colorbar(ax):
    return hasattr(ax, "_colorbar")


def figure_problems(fig, sensors=(), case=None):
    """A list of what is missing from the Figure `fig` (empty when nothing is):

    - an axes showing data (lines, images, collections) without an x and a y label naming a unit
      in parentheses (the x label may sit on another panel sharing the axis, or on the twin of a
      twinx axes); a colour bar without a label with a unit;
    - a legend with two entries of the same text;
    - `sensors` (names): a sensor that no title names; when there are several, an axes showing
      a sensor's vibration (y label in m/s^2 or dB re 1 m/s^2) whose title names none of them;
    - `case` (text): a data axes whose title, or the figure's suptitle, does not contain it."""
    problems = []
    suptitle = fig._suptitle.get_text() if fig._suptitle is not None else ""
    titled = []
    for i, ax in enumerate(fig.axes):
        if not ax.get_visible():
            continue
        where = f"axes {i} ({ax.get_title()!r})"
        if _is_colorbar(ax):
            label = ax.get_ylabel() or ax.get_xlabel()
            if not _UNIT.search(label):
                problems.append(f"{where}: colour bar label {label!r} has no unit")
            continue
        if not _has_data(ax):
            continue
        twin = not ax.get_xlabel() and any(
            other is not ax and other.bbox.bounds == ax.bbox.bounds and other.get_xlabel() for other in fig.axes
        )
        # Panels sharing their x axis are labelled once, at the bottom one.
        shared = any(_UNIT.search(o.get_xlabel()) for o in ax.get_shared_x_axes().get_siblings(ax) if o is not ax)
        if not twin and not shared and not _UNIT.search(ax.get_xlabel()):
            problems.append(f"{where}: x label {ax.get_xlabel()!r} has no unit")
        if not _UNIT.search(ax.get_ylabel()):
            problems.append(f"{where}: y label {ax.get_ylabel()!r} has no unit")
        legend = ax.get_legend()
        if legend is not None:
            texts = [t.get_text() for t in legend.get_texts()]
            dupes = sorted({t for t in texts if texts.count(t) > 1})
            if dupes:
                problems.append(f"{where}: legend entries repeated: {dupes}")
        if not twin:
            titled.append((where, ax.get_title(), "m/s" in ax.get_ylabel()))
    all_titles = " ".join(t for _, t, _ in titled) + " " + suptitle
    for sensor in sensors:
        if sensor not in all_titles:
            problems.append(f"no title names sensor {sensor}")
    if len(sensors) > 1:
        for where, title, vibration in titled:
            if vibration and not any(s in title for s in sensors) and not any(s in suptitle for s in sensors):
                problems.append(f"{where}: title names none of the sensors")
    if case is not None:
        for where, title, _ in titled:
            if case not in title and case not in suptitle:
                problems.append(f"{where}: neither its title nor the suptitle names the case {case!r}")
    return problems

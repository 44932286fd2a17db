"""Argument types and the parser class shared by the commands: every number is checked finite
and in range as it is parsed, and argparse's errors become one-line ConfigErrors."""

from __future__ import annotations

import argparse
import re

from gearbox_mbs.config import (
    DEFAULT_PRESET,
    MAX_DURATION_S,
    MAX_TIME_STEP_S,
    MODEL_KINDS,
    SAMPLE_RATE_HZ,
    check_number,
    load_preset_data,
    preset_names,
    range_text,
)
from gearbox_mbs.errors import ConfigError

PROG = "gearbox-mbs"


class Parser(argparse.ArgumentParser):
    def error(self, message):
        # "argument --stage: '0': allowed ..." from the types below reads as "--stage 0: allowed ...".
        m = re.fullmatch(r"argument ([^:]+): '(.*)'((?: is not [^:]*)?: allowed .*)", message)
        if m:
            value = m.group(2) if m.group(2).strip() else repr(m.group(2))
            message = f"{m.group(1).split('/')[0]} {value}{m.group(3)}"
        # "argument --model: invalid choice: 'x' (choose from 'a', 'b')" reads as "--model 'x': allowed a, b".
        m = re.fullmatch(r"argument ([^:]+): invalid choice: (.*) \(choose from (.*)\)", message)
        if m:
            message = f"{m.group(1).split('/')[0]} {m.group(2)}: allowed {m.group(3).replace(chr(39), '')}"
        # The caller prints "gearbox-mbs: error: ..." once; a command's parser adds its own name.
        command = self.prog.removeprefix(f"{PROG} ") if self.prog.startswith(f"{PROG} ") else ""
        raise ConfigError(f"{command}: {message}" if command else message)


WEAR_MODELS = ("none", "seed", "archard")


def wear_args(p):
    """--wear-model and --severity of the dynamics commands: replace [wear] model and severity."""
    p.add_argument(
        "--wear-model", choices=WEAR_MODELS, help="wear model; replaces [wear] model (default: the config's)"
    )
    p.add_argument(
        "--severity",
        type=severity,
        help="wear severity, 0..1 (dimensionless); replaces [wear] severity (default: the config's)",
    )


def sample_rate_arg(p):
    """--sample-rate (Hz): replaces [solver] sample_rate_hz."""
    p.add_argument(
        "--sample-rate",
        type=number(*SAMPLE_RATE_HZ),
        help=f"output sample rate (Hz), {SAMPLE_RATE_HZ[0]:g}..{SAMPLE_RATE_HZ[1]:g}; replaces "
        f"{config_default('solver', 'sample_rate_hz', 'Hz')}",
    )


def time_step_arg(p):
    """--time-step (s): replaces [solver] time_step_s."""
    p.add_argument(
        "--time-step",
        type=number(0.0, MAX_TIME_STEP_S, low_open=True),
        help="solver time step (s), at most the RK4 stability limit; replaces [solver] time_step_s "
        "(default: chosen from the stiffest mode)",
    )


def config_args(p):
    p.add_argument("config", nargs="?", help="TOML config file (default: the preset)")
    p.add_argument("--preset", help=f"built-in preset: {', '.join(preset_names())} (default {DEFAULT_PRESET})")


def output_args(p, folder: str, what: str, earlier: str, json_help: str | None = None):
    """--out (default `folder`, described as `what`, reusable when it is `earlier` of this
    program), then --json (when `json_help` says what it prints) and --quiet: the flags every
    command that writes a folder shares."""
    p.add_argument(
        "--out",
        default=folder,
        help=f"{what} (default {folder}): new, empty, or {earlier} of this program",
    )
    if json_help is not None:
        p.add_argument("--json", action="store_true", help=json_help)
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")


def config_default(section: str, key: str, unit: str) -> str:
    """'[section] key (default: the config's; V unit in the default preset)': the help of a flag
    that replaces a config key, its default read from the preset so that the help cannot drift."""
    value = load_preset_data(DEFAULT_PRESET).get(section, {}).get(key)
    shown = "" if value is None else f"; {value:g} {unit} in {DEFAULT_PRESET}"
    return f"[{section}] {key} (default: the config's{shown})"


KIND_HELP = {
    "lumped": "lumped (18 DoF)",
    "rigid3d": "rigid3d (3D rigid gears on tilting bearings)",
    "flexible": "flexible (shafts as beams)",
}


def model_args(p, kinds=MODEL_KINDS):
    """--model KIND on a dynamics command: replaces [model] kind; `kinds`: the ones the command
    runs (models.kinds.model_kind says whether this version builds each)."""
    p.add_argument(
        "--model",
        choices=kinds,
        help=f"multibody variant: {', '.join(KIND_HELP[k] for k in kinds)}; replaces [model] kind "
        "(default: the config's, lumped in the default preset)",
    )


def model_override(args) -> dict:
    """{"model.kind": KIND} when --model was given, else {}: the config override of `model_args`."""
    return {"model.kind": args.model} if getattr(args, "model", None) else {}


def checked_model_kind(config, args):
    """The ModelKind of `config` (after --model replaced its [model] kind), refused as bad input
    naming --model or model.kind when this version has no builder for it."""
    from gearbox_mbs.models.kinds import model_kind

    return model_kind(config.model.kind, "--model" if getattr(args, "model", None) else "model.kind")


MAX_JOBS = 256  # far more workers than any one machine's cores; a larger number is a typing error


def number(low=None, high=None, *, low_open=False, high_open=False, integer=False):
    """argparse type: a finite number in the range (whole when `integer`), else a one-line
    refusal that argparse prefixes with the flag's name."""

    def parse(text):
        try:
            value = float(text)
        except ValueError:
            value = text
        if value == 0 and re.search(r"[1-9]", re.split(r"[eE]", text)[0]):
            # 1e-400 reads as 0.0: refused rather than silently taken as zero
            raise argparse.ArgumentTypeError(
                f"{text!r} underflows to 0: allowed {range_text(low, high, low_open, high_open, integer)}"
            )
        try:
            return check_number("", value, low=low, high=high, low_open=low_open, high_open=high_open, integer=integer)
        except ConfigError as e:  # say it with the text as typed: "3", not "3.0"
            problem, _, allowed = str(e).partition(": allowed ")
            _, is_not, kind = problem.partition(" is not ")
            raise argparse.ArgumentTypeError(f"{text!r}{is_not}{kind}: allowed {allowed}") from None

    return parse


severity = number(0.0, 1.0)
duration = number(0.0, MAX_DURATION_S, low_open=True)


def severity_list(text):
    """argparse type for --severities: a non-empty comma-separated list of values in [0, 1]."""
    items = [v.strip() for v in text.split(",")]
    if not text.strip() or "" in items:
        raise argparse.ArgumentTypeError(
            f"{text!r}: allowed a comma-separated list of values in [0, 1], e.g. 0,0.05,0.1 (no empty entries)"
        )
    return [severity(v) for v in items]

"""`gearbox-mbs validate`: the Exudyn model against the independent 18-DoF reference."""

from __future__ import annotations

import json

from ..config import MAX_DURATION_S, VALIDATE_DURATION_S, VALIDATE_SEVERITY, VALIDATE_TOLERANCE, load_config
from ..errors import ConfigError
from ..validation import compare
from .arguments import config_args, duration, model_args, number, severity


def add_parser(sub):
    p = sub.add_parser("validate", help="compare the Exudyn model with the 18-DoF reference")
    config_args(p)
    model_args(p)
    p.add_argument(
        "--severity", type=severity, default=None, help=f"wear severity, 0..1 (default {VALIDATE_SEVERITY:g})"
    )
    p.add_argument(
        "--duration",
        type=duration,
        default=VALIDATE_DURATION_S,
        help=f"simulated time after settling (s), at most {MAX_DURATION_S:g} (default {VALIDATE_DURATION_S:g})",
    )
    p.add_argument(
        "--tolerance",
        type=number(0.0, 1.0, low_open=True),
        default=VALIDATE_TOLERANCE,
        help=f"allowed relative RMS deviation, in (0, 1] (default {VALIDATE_TOLERANCE:g})",
    )
    p.add_argument(
        "--reference-method",
        choices=("DOP853", "rk4"),
        default="DOP853",
        help="DOP853: scipy solve_ivp at rtol 1e-8 (independent integrator, default); "
        "rk4: the reference's own RK4 at the Exudyn step (checks the assembly alone, fast)",
    )
    p.add_argument("--json", action="store_true", help="print the comparison as JSON instead of text")


def run(args) -> int:
    config = load_config(args.config, args.preset, {"model.kind": args.model} if args.model else None)
    if config.model.kind != "lumped":
        # The 18-DoF reference is the lumped model written out by hand; a 3D variant has no
        # independent twin (its checks: tests/test_rigid3d.py, docs/checks.md).
        flag = "--model" if args.model else "model.kind"
        raise ConfigError(
            f"{flag} = {config.model.kind!r}: validate compares the lumped model with its 18-DoF reference; "
            "allowed lumped"
        )
    severity = VALIDATE_SEVERITY if args.severity is None else args.severity
    out = compare(
        config,
        severity=severity,
        duration_s=args.duration,
        tolerance=args.tolerance,
        reference_method=args.reference_method,
    )
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        print(f"validate: severity {severity:g}, {args.duration:g} s after settling, reference {args.reference_method}")
        for name, dev in out["per_sensor"].items():
            print(f"  {name:28s} relative RMS deviation {dev:.2e}")
        for p in out["mesh_harmonic_peaks"]:
            print(
                f"  peak {p['label']:5s} exudyn {p['exudyn_amplitude']:.4g}  reference {p['reference_amplitude']:.4g}"
            )
        print(
            f"  max deviation {out['max_relative_deviation']:.2e} ({out['worst_sensor']}), tolerance "
            f"{out['tolerance']:g}: {'PASS' if out['passed'] else 'FAIL'}"
        )
        print(
            f"  wall time: Exudyn {out['exudyn_wall_s']:.2f} s, reference {out['reference_wall_s']:.2f} s "
            f"(Exudyn {out['speedup']:.1f}x faster)"
        )
    return 0 if out["passed"] else 1

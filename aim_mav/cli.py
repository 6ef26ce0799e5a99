"""The ``aim-mav`` command: thin verbs over the library.

Each verb lives in a module ``cmd_<verb>.py`` of the stage it belongs to (pipelines that
join several stages, such as ``run``, ``track``, ``replay`` and ``demo``, in ``aim_mav.runtime``),
as two functions:
``add_arguments(parser)`` and ``run(args) -> int``. Only the module of the verb being
run is imported, so ``aim-mav --help`` stays fast and a verb's heavy dependencies
(sounddevice, onnxruntime, pymavlink) are loaded only when used.

Any :class:`~aim_mav.errors.AimError` becomes one line on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import warnings
from collections.abc import Sequence

from aim_mav.errors import AimError, AimWarning

__all__ = ["main", "VERBS"]

# verb -> (module, one-line help)
VERBS: dict[str, tuple[str, str]] = {
    "demo": ("aim_mav.runtime.cmd_demo", "simulate, track and stream the embedded default scenario (no hardware)"),
    "simulate": ("aim_mav.sim.cmd_simulate", "render a scenario into a recording with ground truth"),
    "bpf": ("aim_mav.frontend.cmd_bpf", "blade-passing frequency per window of a WAV"),
    "doa": ("aim_mav.frontend.cmd_doa", "direction of arrival per window of a recording"),
    "track": ("aim_mav.runtime.cmd_track", "track a recording in 3-D and write a track CSV"),
    "evaluate": ("aim_mav.eval.cmd_evaluate", "run the paper's experiment suite and write a report"),
    "identify": ("aim_mav.identify.cmd_identify", "identify the drone type from its sound"),
    "replay": ("aim_mav.runtime.cmd_replay", "track a recording and stream it over MAVLink"),
    "audit": ("aim_mav.mavlink.cmd_audit", "check an autopilot's parameters for external navigation"),
    "mock-autopilot": ("aim_mav.mavlink.cmd_mock_autopilot", "a MAVLink endpoint that checks what it receives"),
    "devices": ("aim_mav.audio.cmd_devices", "list audio input devices and recognise known arrays"),
    "run": ("aim_mav.runtime.cmd_run", "live capture -> front end -> tracker -> MAVLink"),
}


def _top_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="aim-mav",
        description="Indoor drone tracking by the sound of its propellers, bridged to MAVLink.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="verbs:\n" + "\n".join(f"  {v:<15} {h}" for v, (_, h) in VERBS.items())
        + "\n\n'aim-mav VERB --help' shows a verb's options.",
    )
    p.add_argument("--version", action="store_true", help="print the version and exit")
    p.add_argument("verb", nargs="?", choices=list(VERBS), metavar="VERB")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    top = _top_parser()
    if not argv or argv[0] in ("-h", "--help"):
        top.print_help()
        return 0 if argv else 2
    if argv[0].startswith("-"):
        args, _ = top.parse_known_args(argv)
        if args.version:
            from aim_mav import __version__

            print(f"aim-mav {__version__}")
            return 0
        top.print_help()
        return 0 if argv else 2
    verb = argv[0]
    if verb not in VERBS:
        top.error(f"unknown verb '{verb}' (choose from {', '.join(VERBS)})")
    module_name, help_text = VERBS[verb]
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as err:
        if err.name != module_name:
            raise
        print(f"aim-mav {verb}: not available in this build ({module_name} is missing)", file=sys.stderr)
        return 2
    parser = argparse.ArgumentParser(prog=f"aim-mav {verb}", description=help_text)
    module.add_arguments(parser)
    args = parser.parse_args(argv[1:])
    from aim_mav.blas import single_threaded_blas

    single_threaded_blas()
    with warnings.catch_warnings():
        warnings.simplefilter("always", AimWarning)
        warnings.showwarning = _show_warning  # type: ignore[assignment]
        try:
            return int(module.run(args) or 0)
        except AimError as err:
            print(f"aim-mav {verb}: {type(err).__name__}: {err}", file=sys.stderr)
            return 2
        except KeyboardInterrupt:
            print(f"aim-mav {verb}: interrupted", file=sys.stderr)
            return 130


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:  # noqa: ANN001
    print(f"warning: {message}", file=sys.stderr)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

"""Front end: frames of array audio -> observations (BPF families, DoA, level, SNR, flags).

Pieces (one implementation per algorithm): :func:`iter_frames`; BPF families
(:class:`BpfAnalyzer`, :func:`estimate_bpf`, :func:`find_peaks`, :func:`bpf_spectrum`);
GCC-PHAT per pair (:func:`gcc_phat`), least-squares DoA over all pairs (:func:`ls_doa`)
with the paper's eq. 2 as the 4-mic special case (:func:`doa_eq2`), the per-frame
estimator with SRP-PHAT refinement (:class:`DoaEstimator`) after echo cancellation
(:class:`EchoCanceller`); input checks, level and SNR
(:func:`check_input`, :func:`band_level_db`); the whole stage (:class:`FrontEnd`,
:func:`observe`). MFCC lives in :mod:`aim_mav.frontend.mfcc`.
"""

from aim_mav.frontend.bpf import BpfAnalyzer, BpfConfig, bpf_spectrum, estimate_bpf, find_peaks
from aim_mav.frontend.doa import (
    DoaConfig,
    DoaEstimator,
    EchoCanceller,
    array_pairs,
    doa_eq2,
    gcc_phat,
    ls_doa,
    tdoa_from_direction,
)
from aim_mav.frontend.frames import iter_frames
from aim_mav.frontend.level import band_level_db, check_input
from aim_mav.frontend.pipeline import FrontEnd, FrontEndConfig, observe

__all__ = [
    "iter_frames",
    "FrontEnd",
    "FrontEndConfig",
    "observe",
    "BpfAnalyzer",
    "BpfConfig",
    "bpf_spectrum",
    "estimate_bpf",
    "find_peaks",
    "DoaConfig",
    "DoaEstimator",
    "EchoCanceller",
    "array_pairs",
    "doa_eq2",
    "gcc_phat",
    "ls_doa",
    "tdoa_from_direction",
    "band_level_db",
    "check_input",
]

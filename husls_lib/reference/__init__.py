"""Walking reference motion (thesis §2.2.2): LAFAN1-H1 CSV loader, resampling, FK features,
and an offline LIPM/ZMP-preview + IK generator with its validation.

Public API: :func:`load_csv`, :func:`write_csv`, :class:`Clip`, :func:`resample`,
:func:`build_reference`, :class:`Reference`, :class:`GaitConfig`, :func:`generate_walk`,
:func:`validate`, :func:`generate_reference_files`, :func:`load_default`.
"""
from husls_lib.reference.lafan import LAFAN_FPS, LAFAN_H1_JOINTS, Clip, load_csv, write_csv
from husls_lib.reference.motion import (SITE_KEYS, Reference, build_reference,
                                        relative_site_features, resample)
from husls_lib.reference.generator import GaitConfig, GeneratedWalk, generate_walk, plan_gait
from husls_lib.reference.validation import BOUNDS, format_report, pd_replay, validate
from husls_lib.reference.files import generate_reference_files, load_default, make_references

__all__ = ["LAFAN_FPS", "LAFAN_H1_JOINTS", "Clip", "load_csv", "write_csv", "SITE_KEYS", "Reference",
           "build_reference", "relative_site_features", "resample", "GaitConfig", "GeneratedWalk",
           "generate_walk", "plan_gait", "BOUNDS", "format_report", "pd_replay", "validate",
           "generate_reference_files", "load_default", "make_references"]

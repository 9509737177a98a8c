"""Certified pipelines (issue 9): library code that joins numeric and algebra.

Every pipeline ends in a certificate (DESIGN.md section 7): a flexion, a
refinement or the demo is polished to machine precision (numeric.polish),
certified by algebra.certificate at its default tolerance, and densified
(numeric.densify) while Theorem 3.2's premises lack positions.  No printing;
functions return records (qmm.pipelines.records).  The command line
(qmm/commands) calls these and prints.
"""
from .certified import certified_sequence, certify_once, input_distance
from .options import PIPELINE_OPTIONS, PipelineOptions
from .records import NOT_CERTIFIED, PipelineResult, Round, StageTime

__all__ = ["certified_sequence", "certify_once", "input_distance", "PipelineOptions", "PIPELINE_OPTIONS",
           "PipelineResult", "Round", "StageTime", "NOT_CERTIFIED"]

"""small10: numeric.voss_refine.FOLD_SIGNS is what the calibration on a catalogue Voss net reads off (the fit
uses the constant instead of calibrating per call)."""
import numeric.voss_refine as vr


def test_fold_signs_are_the_calibrated_signs():
    got = vr._calibrated_signs()
    assert got == vr.FOLD_SIGNS
    assert all(abs(v) == 1.0 for v in got)

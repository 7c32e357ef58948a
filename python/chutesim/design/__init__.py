"""Design studies on chutesim: optimisation to requirements (:mod:`.optimize`) and calibration
to a measured flight (:mod:`.fit`). The public functions are exported as ``chutesim.optimize``
and ``chutesim.fit``."""

"""Reference numbers from the paper (Yang et al., J. Bionic Eng. 2022), for side-by-side
tables. Table 3: the real-pool comparison on the ``table3`` set-up, in SI units here
(reports convert with :data:`eval.metrics.METRIC_SPECS`)."""

from __future__ import annotations

TABLE3_SCENARIO = "table3"
TABLE3_METRICS = ("path_length_m", "time_s", "max_error_m")
# policy name -> the paper's label and its Table 3 row (Length 362 cm -> 3.62 m, ...)
PAPER_LABELS = {"aco": "ACO", "fc": "FC", "pid": "PID", "smc-apf": "SMC-APF"}
PAPER_TABLE3: dict[str, dict[str, float]] = {
    "aco": {"path_length_m": 3.62, "time_s": 21.0, "max_error_m": 0.0945},
    "fc": {"path_length_m": 3.58, "time_s": 19.0, "max_error_m": 0.0856},
    "pid": {"path_length_m": 3.74, "time_s": 23.0, "max_error_m": 0.0978},
    "smc-apf": {"path_length_m": 3.09, "time_s": 16.0, "max_error_m": 0.0563},
}
# decimals the paper prints: Length 362 cm, Time 21 s, Maximum error 9.45 cm
PAPER_DIGITS = {"path_length_m": 0, "time_s": 0, "max_error_m": 2}

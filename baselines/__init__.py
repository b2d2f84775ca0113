"""Classical baselines on the shared Policy interface (``baselines.base``).

``import baselines`` registers ``smc-apf``, ``pid``, ``fc``, ``aco`` and the privileged
``oracle``; build one with
``baselines.make_policy(name)``. See docs/baselines.md.
"""

from baselines import aco as _aco  # noqa: F401  (registers "aco")
from baselines import fc as _fc  # noqa: F401  (registers "fc")
from baselines import oracle as _oracle  # noqa: F401  (registers "oracle")
from baselines import pid as _pid  # noqa: F401  (registers "pid")
from baselines import smc_apf as _smc_apf  # noqa: F401  (registers "smc-apf")
from baselines.base import (
    ObservationLayoutError,
    Policy,
    known_policies,
    make_policy,
    register_policy,
)

__all__ = ["ObservationLayoutError", "Policy", "known_policies", "make_policy",
           "register_policy"]

"""Large-speed asymptotics of a law's reduced system: the slow manifold of the angular
velocity, the averaged equation of the forward momentum and the growth law it gives
(derive.asymptotics.expansion; docs/asymptotics.md)."""

from derive.asymptotics.expansion import MAX_ORDER, ORDER, Asymptotics, NotApplicable, expand

__all__ = ["Asymptotics", "MAX_ORDER", "NotApplicable", "ORDER", "expand"]

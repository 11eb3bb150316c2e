"""The ground-effect laws of Section 3.5.3 (Eq 3.22, 3.23-3.25) and their
validity ranges (Table 3.1). Plant B multiplies its thrust by G(z_r)
(drake_quad.plants.quadrotor, Eq 4.2); ``PlantConfig.ground_effect_law``
picks the law. Re-exported from :mod:`drake_quad.plants.quadrotor`.
"""

from __future__ import annotations

from dataclasses import dataclass

from drake_quad.plants import scalar_math as sm


@dataclass(frozen=True)
class GroundEffectLaw:
    """One ground-effect law of Section 3.5.3 and its validity range from
    Table 3.1 (outside it the law is an extrapolation)."""
    # Thesis equation and source.
    equation: str
    source: str
    # [-] rho of G = 1/(1 - rho (r/(4 z_r))^2); None: QuadrotorParams'
    # ground_effect_rho (Table 6.1's 8.6).
    rho: float | None
    # [m] validity range of z_r (Table 3.1 row 1), or None.
    z_range: tuple[float, float] | None = None
    # [-] validity range of z_r / r (Table 3.1 rows 2-3), or None.
    z_over_r_range: tuple[float, float] | None = None

    def valid(self, z_r: float, r: float) -> bool:
        """True if z_r [m] is inside the law's Table 3.1 range."""
        if self.z_range is not None:
            lo, hi = self.z_range
            return lo < z_r < hi
        lo, hi = self.z_over_r_range
        return lo < z_r / r < hi


# Section 3.5.3's laws. Table 3.1 row 3 (Dragon X8, [81], 0.5 < z_r/r < 3)
# gives a range but the thesis prints no law for it, so none is offered.
GROUND_EFFECT_LAWS = {
    # Eq 3.23-3.25 (the default): the quadrotor law of [78].
    "quadrotor": GroundEffectLaw(
        equation="Eq 3.23-3.25", source="[78], Table 3.1 row 1",
        rho=None, z_range=(0.43, 4.0)),
    # Eq 3.22: Cheeseman and Bennett's single-rotor law, rho = 1.
    "cheeseman_bennett": GroundEffectLaw(
        equation="Eq 3.22", source="[79], Table 3.1 row 2", rho=1.0,
        z_over_r_range=(0.5, 2.0)),
}


def ground_effect(z_r, rho, r, G_max):
    """Eq 3.25: G = 1 / (1 - rho (r / (4 z_r))^2), z_r the rotor-plane height
    (rho = 1: Eq 3.22, Cheeseman and Bennett; see GROUND_EFFECT_LAWS).

    Eq 3.25 is singular at z_r = (r/4) sqrt(rho) (0.1397 m for the thesis's
    r, rho) and negative below it; G is capped at ``G_max``, which it reaches
    at z_r = (r/4) sqrt(rho / (1 - 1/G_max)). Any scalar type.
    """
    ratio = rho / (1.0 - 1.0 / G_max)
    z_cap = (r / 4.0) * sm.sqrt(ratio)
    z_eff = sm.maximum(z_r, z_cap)
    q = r / (4.0 * z_eff)
    return 1.0 / (1.0 - rho * q * q)


__all__ = ["GROUND_EFFECT_LAWS", "GroundEffectLaw", "ground_effect"]

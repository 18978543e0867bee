"""``cradle bench`` section a, the user's figure: ``sc.wet_pair_restitution`` collisions per
second at 1e4, 1e5 and 1e6 Stokes numbers (the whole call: the pair resolved, the inputs
checked, the closed form, St* by multisection, the output arrays), beside the closed form's
per-speed Newton on the same speeds (the path every speed took before the one-mass
inverse of forces/wet_normal_inverse.py; taken here by giving m per speed), with the
largest difference in e_w between the two.  Measured, never asserted."""
from __future__ import annotations

from stokes_cradle.runners.bench.timing import best_of


def wet_pair_api_rates(sizes, repeat: int, out, table) -> None:
    """Rows (St values, wall ms and collisions/s of the API call, of the per-speed Newton,
    the ratio, max |de_w|) for each size in ``sizes``; ``table(headers, rows, out)`` prints."""
    import numpy as np

    from stokes_cradle.forces.wet_normal import wet_normal_collision
    from stokes_cradle.runners.api import resolve, wet_pair_restitution
    from stokes_cradle.runners.theory.wet_pair import pair_params

    p = pair_params(resolve("wet-pair", None))
    out("  sc.wet_pair_restitution(St) on the default wet pair, St 0.1-30 log-spaced (St* ~ 1.43), the whole call; "
        f"beside it the closed form's per-speed Newton (m given per speed) on the same speeds; best of {repeat}")
    rows = []
    for n in sizes:
        St = np.geomspace(0.1, 30.0, n)
        reps = repeat if n <= 100_000 else max(1, repeat // 2)
        t_api, res = best_of(lambda: wet_pair_restitution(St), reps)
        v = res["v_imp"]
        m = np.full(n, p["m"])
        t_old, old = best_of(lambda: wet_normal_collision(v, **dict(p, m=m)), reps)
        rows.append([f"{n:,}", f"{t_api * 1e3:.1f}", f"{n / t_api / 1e6:.2f} M/s", f"{t_old * 1e3:.1f}",
                     f"{n / t_old / 1e6:.2f} M/s", f"{t_old / t_api:.1f}x",
                     f"{float(np.max(np.abs(res['e_w'] - old.e_w))):.1e}"])
    table(["St values", "API ms", "API collisions/s", "per-speed ms", "per-speed collisions/s", "ratio",
           "max |de_w|"], rows, out)

"""Thesis Fig. 4.2 from Python: libration of the rigid ribbon while an 800 kg climber ascends
it at 280 km/h (T_R = 0.1), with the closed form of §4.2 beside the integration.

    pip install ./python matplotlib      # or: cd python && maturin develop --release
    python examples/fig4_2.py            # writes fig4_2.png (and shows it if it can)

Notebook-style: each block can be run as a cell.
"""
import pathlib

import matplotlib

matplotlib.use("Agg")  # writes a file; remove this line in a notebook
import matplotlib.pyplot as plt

import space_elevator as se

# %% Run the thesis scenario (30 days, hourly outputs); the GIL is released while it integrates.
here = pathlib.Path(__file__).resolve().parent
scenario = here.parent / "scenarios" / "thesis-fig4-2.toml"
summary, series = se.run(scenario)
days = series["t_days"]
print(f"max |α| = {summary['max_abs_libration_rad']:.4e} rad, "
      f"residual after arrival = {summary['residual_libration_rad']:.4e} rad, "
      f"arrival at {summary['last_arrival_days']:.2f} days")

# %% Fig. 4.2: α(t) in milliradians, and the climber's altitude.
fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(7, 6))
top.plot(days, 1e3 * series["alpha_rad"], label="integrated (CVODE)")
top.plot(days, 1e3 * series["alpha_closed_form_rad"], "--", label="closed form (§4.2)")
top.set_ylabel("libration α (mrad)")
top.legend()
top.set_title("Fig. 4.2: 800 kg climber, ground to tip, 280 km/h, T_R = 0.1")
bottom.plot(days, series["climber0_altitude_m"] / 1e3)
bottom.set_ylabel("climber altitude (km)")
bottom.set_xlabel("time (days)")
fig.tight_layout()
out = pathlib.Path("fig4_2.png")
fig.savefig(out, dpi=120)
print(f"wrote {out}")

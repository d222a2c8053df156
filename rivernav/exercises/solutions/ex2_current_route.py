"""Reference answer to exercise 2, with the reasoning a student should give.

- Slack water: energy = power x time at a fixed speed, so the shortest route wins: the straight narrow
  channel north of the island.
- With the stream: the main channel's fast mid-stream water (up to ~2 m/s) adds far more ground speed
  than the narrow channel's slow water, enough to pay for the longer way round: south.
- Against the stream: a head current subtracts from the ground speed; the narrow channel is short *and*
  slow (shallow water flows slowly, Manning's formula), so north, keeping close to the bank.
- Energy ratio: per metre, energy ~ 1 / ground speed. Downstream the route gains ~1.1 m/s on average,
  upstream it loses ~0.55 m/s (it picks its water): (3 + 1.1) / (3 - 0.55) ~ 1.7, against the naive
  (3 + 1) / (3 - 1) = 2 for the mean current.
"""

prediction = {"slack water": "north", "with the stream": "south", "against the stream": "north"}
energy_ratio = (3.0 + 1.1) / (3.0 - 0.55)

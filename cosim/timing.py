"""The fixed time step of the model."""

TTI_MS = 1
"""The TTI and the plant step: 1 ms (Table I; numerology mu = 0, the 1 ms slot of 15 kHz
subcarriers). A shorter TTI of a higher numerology is what a scheme's sub-slots model: round
robin's I sub-slots of 1/I ms each. The plant is a 1 ms discrete-time model, so its force
changes only at millisecond boundaries."""

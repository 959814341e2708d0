"""Written by tools/gen-python-lcm (the other modules here by lcm-gen, their boolean arrays
made lists): the lcm-gen that made this package's message types, and their sources."""
LCM_GEN_VERSION = "1.3.1"
SOURCES = [
    "lcm/adc_t.lcm",
    "lcm/dac_t.lcm",
    "lcm/frame_batch_t.lcm",
    "lcm/frame_t.lcm",
    "lcm/hil_run_t.lcm",
    "lcm/run_t.lcm",
]

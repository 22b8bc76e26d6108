# sim/: the simulation kernel. Standard library only. Most of it is header-only
# (clock.h, fifo.h, sram.h, delay.h, stall.h, error.h); the cold parts live here.
add_library(vpsim_sim STATIC
  stats.cpp      # Stats: named counters and values with units
  registry.cpp   # Registry: components for dumps, their counters into Stats
  watchdog.cpp   # Watchdog: no-progress detection with the registry's dump
)
vpsim_library_includes(vpsim_sim)

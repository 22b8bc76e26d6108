# golden/arith/: the arithmetic the golden and the hardware model share, one
# definition per operation (docs/numerics.md), and the tables it looks up.
add_library(vpsim_arith STATIC
  transfer.cpp       # transfer-function, preintegration and gradient-modulation tables
  number_format.cpp  # number formats: names and their parsing (the quantizer is inline)
)
vpsim_library_includes(vpsim_arith)
target_link_libraries(vpsim_arith PUBLIC vpsim_scene PRIVATE TBB::tbb)

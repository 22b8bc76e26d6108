// toml++'s implementation compiled into fuzz_scene and fuzz_hw_config with
// the fuzzer's coverage and sanitizers. Debian ships toml++ as a shared
// library (TOML_HEADER_ONLY=0), which libFuzzer cannot see into; these
// definitions take precedence over the library's when a harness is linked,
// so the TOML parser itself is instrumented and coverage-guided. Same
// headers, same configuration as golden/scene/scene.cpp and hwmodel/hw_config.cpp.
#define TOML_IMPLEMENTATION
#include <toml++/toml.h>

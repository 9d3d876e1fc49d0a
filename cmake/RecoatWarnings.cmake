# Project-wide compile flags, applied through the interface target recoat_flags so that
# third-party code (Eigen, GoogleTest) is not held to our warning level.
add_library(recoat_flags INTERFACE)
target_compile_options(recoat_flags INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor)
# sqrt() need not set errno: lets it compile to one instruction (NaN/Inf still propagate).
target_compile_options(recoat_flags INTERFACE -fno-math-errno)
# GCC 12 reports std::string concatenation as overlapping memcpy (GCC bug 105651).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(recoat_flags INTERFACE -Wno-restrict)
endif()
if(RECOAT_NATIVE)
  target_compile_options(recoat_flags INTERFACE -march=native)
endif()
if(RECOAT_SANITIZE)
  # Undefined behaviour stops the program like an address error does: a report that only prints
  # let the CSV fuzzer pass an out-of-range float-to-int conversion.
  target_compile_options(recoat_flags INTERFACE -fsanitize=address,undefined -fno-sanitize-recover=undefined
                                                -fno-omit-frame-pointer)
  target_link_options(recoat_flags INTERFACE -fsanitize=address,undefined -fno-sanitize-recover=undefined)
endif()
if(RECOAT_FUZZ)  # coverage hooks in every library, so the fuzzer sees what an input reached
  target_compile_options(recoat_flags INTERFACE -fsanitize=fuzzer-no-link)
endif()

# libFuzzer targets (clang only), built by scripts/fuzz.sh with -DRECOAT_FUZZ=ON, which also
# builds every library with AddressSanitizer and UBSan (RECOAT_SANITIZE) and coverage hooks.
foreach(target fuzz_spec fuzz_particles_csv)
  add_executable(${target} ${target}.cpp)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
target_link_libraries(fuzz_spec PRIVATE recoat::spec recoat_flags)
target_link_libraries(fuzz_particles_csv PRIVATE recoat::io recoat_flags)

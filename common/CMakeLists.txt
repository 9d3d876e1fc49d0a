# Small pieces the server and the client share (no engine code: the client links only this).
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
add_library(recoat_common src/sha256.cpp src/atomic_file.cpp)
add_library(recoat::common ALIAS recoat_common)
target_include_directories(recoat_common PUBLIC include)
target_link_libraries(recoat_common PRIVATE OpenSSL::Crypto recoat_flags)

find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(recoat_engine_tests
  engine/test_collision.cpp
  engine/test_adhesion.cpp
  engine/test_rolling.cpp
  engine/test_conservation.cpp
  engine/test_neighbors.cpp
  engine/test_stability.cpp
  engine/test_threads.cpp
  engine/test_validation.cpp
  engine/test_powder.cpp
  engine/test_walls.cpp
  engine/test_layer_metrics.cpp
  engine/test_recoating.cpp
  engine/test_sleep.cpp
  engine/test_settled_bed.cpp
  engine/test_coulomb_spring.cpp
  engine/test_run_plan.cpp
  engine/test_reference_forces.cpp
  engine/test_checkpoint.cpp
  engine/test_run_checkpoint.cpp
)
target_link_libraries(recoat_engine_tests PRIVATE recoat::engine recoat_flags GTest::gtest_main)
# A few tests hold internal pieces (contact sub-models) to their invariants directly.
target_include_directories(recoat_engine_tests PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)
# ctest runs two tests at once on two cores: one OpenMP thread each (tests that are about
# threads ask for their count explicitly), and no spin-waiting at barriers.
# Under the sanitizers (scripts/sanitize.sh) the process tests run about 10 times slower.
if(RECOAT_SANITIZE)
  set(recoat_engine_timeout 3000)
else()
  set(recoat_engine_timeout 300)
endif()
gtest_discover_tests(recoat_engine_tests PROPERTIES LABELS engine TIMEOUT ${recoat_engine_timeout}
  ENVIRONMENT "OMP_NUM_THREADS=1;OMP_WAIT_POLICY=PASSIVE")

add_executable(recoat_spec_tests spec/test_spec_json.cpp spec/test_against_schema.cpp)
target_link_libraries(recoat_spec_tests PRIVATE recoat::spec recoat_flags GTest::gtest_main)
target_compile_definitions(recoat_spec_tests PRIVATE RECOAT_SCHEMA_DIR="${PROJECT_SOURCE_DIR}/schemas")
gtest_discover_tests(recoat_spec_tests PROPERTIES LABELS spec TIMEOUT 120
  ENVIRONMENT "OMP_NUM_THREADS=1;OMP_WAIT_POLICY=PASSIVE")

add_executable(recoat_pipeline_tests pipeline/test_settled_bed_folder.cpp)
target_link_libraries(recoat_pipeline_tests PRIVATE recoat::pipeline recoat_flags GTest::gtest_main)
gtest_discover_tests(recoat_pipeline_tests PROPERTIES LABELS pipeline TIMEOUT 60)

add_test(NAME runner.cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/runner/test_runner.sh $<TARGET_FILE:recoat>
         ${PROJECT_SOURCE_DIR}/examples)
set_tests_properties(runner.cli PROPERTIES LABELS runner TIMEOUT 120)

# Debian's interpreter, where apt puts python3-jsonschema and python3-h5py (another python3 may
# come first on PATH).
find_program(RECOAT_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT RECOAT_PYTHON)
  find_program(RECOAT_PYTHON python3 REQUIRED)
endif()

add_test(NAME docs.citations COMMAND ${RECOAT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/docs/test_citations.py ${PROJECT_SOURCE_DIR})
set_tests_properties(docs.citations PROPERTIES LABELS docs TIMEOUT 60)

add_test(NAME schemas.contract COMMAND ${RECOAT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/schemas/test_schemas.py
         ${PROJECT_SOURCE_DIR}/schemas ${PROJECT_SOURCE_DIR}/examples $<TARGET_FILE:recoat>)
set_tests_properties(schemas.contract PROPERTIES LABELS schemas TIMEOUT 120)

# Where ParaView is installed, the results test also opens every sidecar in pvbatch. Without it
# the check is skipped (and says so), unless RECOAT_REQUIRE_PARAVIEW is on: scripts/build.sh turns
# it on with RECOAT_WITH_PARAVIEW=1 (scripts/test.sh's default, and CI's), so there a missing
# pvbatch is a configure error, never a silent skip. No pvbatch means no argument at all: an empty
# one would be taken for a program to start.
option(RECOAT_REQUIRE_PARAVIEW "Fail configuration when ParaView's pvbatch is not found" OFF)
find_program(RECOAT_PVBATCH pvbatch)
set(recoat_paraview_args "")
if(RECOAT_PVBATCH)
  set(recoat_paraview_args --pvbatch ${RECOAT_PVBATCH})
elseif(RECOAT_REQUIRE_PARAVIEW)
  message(FATAL_ERROR "RECOAT_REQUIRE_PARAVIEW is on but pvbatch was not found: "
                      "install Debian's paraview and python3-paraview (scripts/setup.sh does with RECOAT_WITH_PARAVIEW=1)")
else()
  message(STATUS "pvbatch not found: runner.results skips the ParaView check (RECOAT_WITH_PARAVIEW=1 bash scripts/setup.sh installs it)")
endif()
add_test(NAME runner.results COMMAND ${RECOAT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/runner/test_results.py $<TARGET_FILE:recoat>
         ${PROJECT_SOURCE_DIR}/schemas ${recoat_paraview_args})
set_tests_properties(runner.results PROPERTIES LABELS runner TIMEOUT 300 ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")

# The job service over HTTP: a server per case on an ephemeral port with a temporary data folder.
foreach(case quick errors idempotency cancel restart checkpoint concurrency api)
  add_test(NAME service.${case} COMMAND ${RECOAT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/server/test_service.py ${case}
           $<TARGET_FILE:recoat-server> $<TARGET_FILE:recoat-client> ${PROJECT_SOURCE_DIR})
  set_tests_properties(service.${case} PROPERTIES LABELS service TIMEOUT 600)
endforeach()

# The service under hostile input, slow clients, its limits, SIGKILL cycles and a full disk
# (disk_full mounts a tmpfs in its own mount namespace: skipped, code 77, where it cannot).
foreach(case corpus limits slow_clients crash_cycles disk_full)
  add_test(NAME hostile.${case} COMMAND ${RECOAT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/hostile/run_hostile.py ${case}
           $<TARGET_FILE:recoat-server> ${PROJECT_SOURCE_DIR})
  set_tests_properties(hostile.${case} PROPERTIES LABELS hostile TIMEOUT 600 SKIP_RETURN_CODE 77)
endforeach()

add_executable(recoat_service_tests server/test_job_service.cpp)
target_compile_definitions(recoat_service_tests PRIVATE RECOAT_EXAMPLES="${PROJECT_SOURCE_DIR}/examples")
target_link_libraries(recoat_service_tests PRIVATE recoat_service recoat_flags GTest::gtest_main)
gtest_discover_tests(recoat_service_tests PROPERTIES LABELS service TIMEOUT 120
  ENVIRONMENT "OMP_NUM_THREADS=1;OMP_WAIT_POLICY=PASSIVE")

# scripts/fresh-check.sh under bad conditions (full disk, stale mount, no network): clear messages,
# no mount or root left behind. Needs root and mount namespaces, else skipped with the reason.
add_test(NAME scripts.fresh_check_errors COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/test_fresh_check.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(scripts.fresh_check_errors PROPERTIES LABELS scripts TIMEOUT 120 SKIP_RETURN_CODE 77)

# The Slurm executor against a real one-node cluster on localhost (munged, slurmctld, slurmd from
# Debian's slurm-wlm, started by the test; tests/server/slurm_cluster.py). One at a time: each
# starts its own cluster, and their time-limit and lost-node cases need the CPUs they ask for.
foreach(case same_as_local sweep cancel restart node_lost failures refused)
  add_test(NAME slurm.${case} COMMAND ${RECOAT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/server/test_slurm.py ${case}
           $<TARGET_FILE:recoat-server> $<TARGET_FILE:recoat-client> ${PROJECT_SOURCE_DIR})
  set_tests_properties(slurm.${case} PROPERTIES LABELS slurm TIMEOUT 600 SKIP_RETURN_CODE 77 RESOURCE_LOCK slurm
                       ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")
endforeach()

# The study driver (studies/meier2019/study.py) on the tiny spec: sweep, save as runs land, resume.
add_test(NAME studies.driver COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/studies/test_study_driver.sh
         ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(studies.driver PROPERTIES LABELS studies TIMEOUT 600 ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")

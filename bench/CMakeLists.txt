find_package(benchmark REQUIRED)
file(GLOB TANDEM_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(tandem_bench ${TANDEM_BENCH_SOURCES})
target_link_libraries(tandem_bench PRIVATE ${TANDEM_EXPORTED_TARGETS} benchmark::benchmark benchmark::benchmark_main
                                           tandem_warnings)
target_compile_definitions(tandem_bench PRIVATE TANDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# ijpf::filter: the prior, the particle filter and the exact reference estimator. Eigen only: no
# Bullet, OpenCV or serial code, so the same estimator runs on either backend.

# The hot loops, once per instruction set; dispatch.cc picks one at run time.
set(kernel_sources src/kernels_generic.cc)
set(have_x86 0)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  set(have_x86 1)
  list(APPEND kernel_sources src/kernels_avx2.cc src/kernels_avx512.cc)
  set_source_files_properties(src/kernels_avx2.cc PROPERTIES COMPILE_OPTIONS "-march=x86-64-v3")
  set_source_files_properties(src/kernels_avx512.cc PROPERTIES
                              COMPILE_OPTIONS "-march=x86-64-v4;-mprefer-vector-width=512")
endif()
# fp-contract: ISO mode turns fused multiply-add off; math-errno off lets sqrt vectorize.
set_source_files_properties(${kernel_sources} PROPERTIES OBJECT_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/kernels.inc)

add_library(ijpf_filter
  src/dispatch.cc
  src/estimator.cc
  src/io.cc
  src/linear_posterior.cc
  src/online.cc
  src/particle_filter.cc
  src/prior.cc
  src/resample.cc
  src/rng.cc
  src/synthetic.cc
  src/trials.cc
  ${kernel_sources})
add_library(ijpf::filter ALIAS ijpf_filter)
set_target_properties(ijpf_filter PROPERTIES EXPORT_NAME filter POSITION_INDEPENDENT_CODE ON)
target_compile_definitions(ijpf_filter PRIVATE IJPF_HAVE_X86_KERNELS=${have_x86})
target_compile_options(ijpf_filter PRIVATE
  $<$<COMPILE_LANGUAGE:CXX>:-ffp-contract=fast>)
set_property(SOURCE ${kernel_sources} APPEND PROPERTY COMPILE_OPTIONS -fno-math-errno -O3)
target_include_directories(ijpf_filter PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(ijpf_filter
  PUBLIC Eigen3::Eigen
  PRIVATE nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX ijpf_options)
install(TARGETS ijpf_filter EXPORT ijpfTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

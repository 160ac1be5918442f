# CMake toolchain file: Cortex-M4F (STM32F4) with Debian's gcc-arm-none-eabi + newlib.
#   cmake -S . -B build-arm -G Ninja --toolchain cmake/arm-none-eabi.cmake -DTANDEM_CORE_ONLY=ON
#     builds only the real-time core (libtandem_core.a) for the MCU;
#   cmake -S firmware -B build-arm --toolchain cmake/arm-none-eabi.cmake
#     builds the QEMU firmware image (docs/firmware.md).
# Debian packages: gcc-arm-none-eabi, libnewlib-arm-none-eabi, libstdc++-arm-none-eabi-newlib (C++
# headers such as <cmath>, which Eigen needs).
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)

set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_CXX_COMPILER arm-none-eabi-g++)
set(CMAKE_ASM_COMPILER arm-none-eabi-gcc)
set(CMAKE_AR arm-none-eabi-ar CACHE FILEPATH "")
set(CMAKE_RANLIB arm-none-eabi-ranlib CACHE FILEPATH "")
set(CMAKE_SIZE arm-none-eabi-size CACHE FILEPATH "")
set(CMAKE_OBJCOPY arm-none-eabi-objcopy CACHE FILEPATH "")

# No executable can run on the build machine: test the compilers with a static library.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

# Cortex-M4 with the single-precision FPU, hard-float ABI. Code and data in their own sections so
# --gc-sections drops what the image does not use. No exceptions, no RTTI anywhere on the target.
set(TANDEM_ARM_CPU_FLAGS "-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard")
set(CMAKE_C_FLAGS_INIT "${TANDEM_ARM_CPU_FLAGS} -ffunction-sections -fdata-sections")
# EIGEN_ALLOCA: Eigen takes the scratch buffers of its dynamic-size kernels (triangular solves, GEMV
# with a strided destination, GEMM blocking) from alloca only where it knows alloca (Linux, macOS,
# MSVC); on bare metal it would call malloc for them instead. The core's matrices have fixed maximum
# sizes, so these buffers are a few dozen bytes: on the stack, as on the host.
set(CMAKE_CXX_FLAGS_INIT
    "${TANDEM_ARM_CPU_FLAGS} -ffunction-sections -fdata-sections -fno-exceptions -fno-rtti -fno-threadsafe-statics -DEIGEN_ALLOCA=__builtin_alloca")
set(CMAKE_ASM_FLAGS_INIT "${TANDEM_ARM_CPU_FLAGS}")
set(CMAKE_EXE_LINKER_FLAGS_INIT "${TANDEM_ARM_CPU_FLAGS} -Wl,--gc-sections")

# Libraries and headers of the target come from the cross toolchain only; Eigen (header-only,
# architecture-independent) is the one package found on the build machine.
set(CMAKE_FIND_ROOT_PATH /usr/lib/arm-none-eabi)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)
if(NOT Eigen3_DIR AND EXISTS /usr/share/eigen3/cmake/Eigen3Config.cmake)
  set(Eigen3_DIR /usr/share/eigen3/cmake CACHE PATH "Eigen3 CMake package (header-only, host copy)")
endif()

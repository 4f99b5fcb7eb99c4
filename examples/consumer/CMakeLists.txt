# A stand-alone project that uses an installed libintrinsic:
#   cmake -S examples/consumer -B build/consumer -DCMAKE_PREFIX_PATH=<install prefix>
cmake_minimum_required(VERSION 3.25)
project(IntrinsicConsumer LANGUAGES CXX)

find_package(Intrinsic CONFIG REQUIRED)

add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE Intrinsic::intrinsic)

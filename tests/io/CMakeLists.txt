intrinsic_add_test(io image_io_test)

intrinsic_add_test(io image_io_test)
intrinsic_add_test(io layers_test LIBS OpenImageIO::OpenImageIO)
intrinsic_add_test(io ply_test)
intrinsic_add_test(io stroke_file_test)

intrinsic_add_test(io image_io_test)
intrinsic_add_test(io rgbd_sequence_test)
intrinsic_add_test(io colmap_test)

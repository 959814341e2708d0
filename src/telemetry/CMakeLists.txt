hybridsim_layer(telemetry SOURCES csv_writer.cpp frame_layout.cpp lcm_log.cpp lcm_publisher.cpp report.cpp)

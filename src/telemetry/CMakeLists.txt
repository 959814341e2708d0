hybridsim_layer(telemetry SOURCES csv_writer.cpp frame_layout.cpp lcm_log.cpp lcm_log_analysis.cpp lcm_log_csv.cpp lcm_publisher.cpp report.cpp)

hybridsim_layer(telemetry SOURCES csv_writer.cpp frame_layout.cpp lcm_log.cpp lcm_log_analysis.cpp lcm_log_csv.cpp lcm_encode.cpp lcm_publisher.cpp lcm_run_message.cpp lcm_url.cpp report.cpp)

coordinate_system: reference_image
crowd_sim:
  agent_groups:
    - {agents_name: [tinyRobot], agents_number: 1, group_id: 0, profile_selector: external_agent, state_selector: external_static, x: 0, y: 0}
  agent_profiles:
    - {ORCA_tau: 1, ORCA_tauObst: 0.4, class: 1, max_accel: 0, max_angle_vel: 0, max_neighbors: 10, max_speed: 0, name: external_agent, neighbor_dist: 5, obstacle_set: 1, pref_speed: 0, r: 0.25}
  enable: 0
  goal_sets: []
  model_types: []
  obstacle_set: {class: 1, file_name: L1_navmesh.nav, type: nav_mesh}
  states:
    - {final: 1, goal_set: -1, name: external_static, navmesh_file_name: ""}
  transitions: []
  update_time_step: 0.1
graphs:
  {}
levels:
  L1:
    doors:
      - [21, 22, {motion_axis: [1, start], motion_degrees: [3, 90], motion_direction: [2, -1], name: [1, front_door], plugin: [1, normal], right_left_ratio: [3, 1], type: [1, hinged]}]
      - [25, 24, {motion_axis: [1, start], motion_degrees: [3, 90], motion_direction: [2, -1], name: [1, dining_door], plugin: [1, normal], right_left_ratio: [3, 1], type: [1, double_hinged]}]
      - [7, 10, {motion_axis: [1, start], motion_degrees: [3, 90], motion_direction: [2, -1], name: [1, bathroom_door], plugin: [1, normal], right_left_ratio: [3, 1], type: [1, hinged]}]
      - [14, 4, {motion_axis: [1, start], motion_degrees: [3, 90], motion_direction: [2, -1], name: [1, bd1_door], plugin: [1, normal], right_left_ratio: [3, 1], type: [1, hinged]}]
      - [17, 50, {motion_axis: [1, start], motion_degrees: [3, 90], motion_direction: [2, -1], name: [1, bd2_door], plugin: [1, normal], right_left_ratio: [3, 1], type: [1, hinged]}]
      - [37, 30, {motion_axis: [1, start], motion_degrees: [3, 90], motion_direction: [2, 1], name: [1, laundry_door], plugin: [1, normal], right_left_ratio: [3, 1], type: [1, hinged]}]
      - [16, 13, {motion_axis: [1, start], motion_degrees: [3, 90], motion_direction: [2, 1], name: [1, bd1_cloth_door], plugin: [1, normal], right_left_ratio: [3, 1], type: [1, sliding]}]
      - [38, 39, {motion_axis: [1, start], motion_degrees: [3, 90], motion_direction: [2, 1], name: [1, bd2_toilet_door], plugin: [1, normal], right_left_ratio: [3, 1], type: [1, hinged]}]
      - [31, 27, {motion_axis: [1, start], motion_degrees: [3, 90], motion_direction: [2, -1], name: [1, kitchen_door], plugin: [1, normal], right_left_ratio: [3, 1], type: [1, sliding]}]
    drawing:
      filename: home_world.png
    elevation: 0
    floors:
      - parameters: {ceiling_scale: [3, 1], ceiling_texture: [1, white_beige_tiles], indoor: [2, 0], texture_name: [1, white_beige_tiles], texture_rotation: [3, 0], texture_scale: [3, 1]}
        vertices: [1, 20, 23, 26, 28, 29, 43, 42, 41, 2]
    lanes:
      - [51, 52, {bidirectional: [4, true], demo_mock_floor_name: [1, ""], demo_mock_lift_name: [1, ""], graph_idx: [2, 0], orientation: [1, ""], speed_limit: [3, 0]}]
      - [52, 53, {bidirectional: [4, true], demo_mock_floor_name: [1, ""], demo_mock_lift_name: [1, ""], graph_idx: [2, 0], orientation: [1, ""], speed_limit: [3, 0]}]
      - [53, 54, {bidirectional: [4, true], demo_mock_floor_name: [1, ""], demo_mock_lift_name: [1, ""], graph_idx: [2, 0], orientation: [1, ""], speed_limit: [3, 0]}]
      - [54, 55, {bidirectional: [4, true], demo_mock_floor_name: [1, ""], demo_mock_lift_name: [1, ""], graph_idx: [2, 0], orientation: [1, ""], speed_limit: [3, 0]}]
      - [52, 56, {bidirectional: [4, true], demo_mock_floor_name: [1, ""], demo_mock_lift_name: [1, ""], graph_idx: [2, 0], orientation: [1, ""], speed_limit: [3, 0]}]
      - [53, 57, {bidirectional: [4, true], demo_mock_floor_name: [1, ""], demo_mock_lift_name: [1, ""], graph_idx: [2, 0], orientation: [1, ""], speed_limit: [3, 0]}]
      - [57, 58, {bidirectional: [4, true], demo_mock_floor_name: [1, ""], demo_mock_lift_name: [1, ""], graph_idx: [2, 0], orientation: [1, ""], speed_limit: [3, 0]}]
      - [58, 59, {bidirectional: [4, true], demo_mock_floor_name: [1, ""], demo_mock_lift_name: [1, ""], graph_idx: [2, 0], orientation: [1, ""], speed_limit: [3, 0]}]
      - [59, 60, {bidirectional: [4, true], demo_mock_floor_name: [1, ""], demo_mock_lift_name: [1, ""], graph_idx: [2, 0], orientation: [1, ""], speed_limit: [3, 0]}]
      - [58, 61, {bidirectional: [4, true], demo_mock_floor_name: [1, ""], demo_mock_lift_name: [1, ""], graph_idx: [2, 0], orientation: [1, ""], speed_limit: [3, 0]}]
      - [61, 62, {bidirectional: [4, true], demo_mock_floor_name: [1, ""], demo_mock_lift_name: [1, ""], graph_idx: [2, 0], orientation: [1, ""], speed_limit: [3, 0]}]
      - [62, 63, {bidirectional: [4, true], demo_mock_floor_name: [1, ""], demo_mock_lift_name: [1, ""], graph_idx: [2, 0], orientation: [1, ""], speed_limit: [3, 0]}]
      - [52, 64, {bidirectional: [4, true], demo_mock_floor_name: [1, ""], demo_mock_lift_name: [1, ""], graph_idx: [2, 0], orientation: [1, ""], speed_limit: [3, 0]}]
    layers:
      {}
    measurements:
      - [18, 19, {distance: [3, 8]}]
    models:
      - {dispensable: false, model_name: OpenRobotics/BathroomSink, name: OpenRobotics/BathroomSink, static: true, x: 187.438, y: 442.767, yaw: -3.1416, z: 0.5}
      - {dispensable: false, model_name: OpenRobotics/Bookshelf, name: OpenRobotics/Bookshelf, static: true, x: 113.643, y: 296.654, yaw: 0, z: 0}
      - {dispensable: false, model_name: OpenRobotics/CoffeeTable, name: OpenRobotics/CoffeeTable, static: true, x: 157.92, y: 637.5839999999999, yaw: 1.5708, z: 0}
      - {dispensable: false, model_name: OpenRobotics/Drawer, name: OpenRobotics/Drawer, static: true, x: 244.998, y: 42.801, yaw: -0, z: 0}
      - {dispensable: false, model_name: OpenRobotics/Drawer, name: OpenRobotics/Drawer, static: true, x: 341.319, y: 65.80800000000001, yaw: -0, z: 0}
      - {dispensable: false, model_name: OpenRobotics/Fridge, name: OpenRobotics/Fridge, static: true, x: 351.262, y: 324.696, yaw: -0, z: 0}
      - {dispensable: false, model_name: OpenRobotics/KitchenCountertop, name: OpenRobotics/KitchenCountertop, static: true, x: 450.146, y: 320.268, yaw: -1.5708, z: 0}
      - {dispensable: false, model_name: OpenRobotics/KitchenSink, name: OpenRobotics/KitchenSink, static: true, x: 351.548, y: 420.501, yaw: 1.5708, z: 0}
      - {dispensable: false, model_name: OpenRobotics/Sofa, name: OpenRobotics/Sofa, static: true, x: 153.467, y: 725.756, yaw: 1.5708, z: 0}
      - {dispensable: false, model_name: OpenRobotics/MiniSofa, name: OpenRobotics/MiniSofa, static: true, x: 65.17, y: 619.966, yaw: 3.1416, z: 0}
      - {dispensable: false, model_name: OpenRobotics/MiniSofa, name: OpenRobotics/MiniSofa, static: true, x: 65.17, y: 672.444, yaw: 3.1416, z: 0}
      - {dispensable: false, model_name: OpenRobotics/Toilet, name: OpenRobotics/Toilet, static: true, x: 109.318, y: 419.216, yaw: 1.5708, z: 0}
      - {dispensable: false, model_name: OpenRobotics/TrashBin, name: OpenRobotics/TrashBin, static: true, x: 390.035, y: 433.377, yaw: 1.5708, z: 0}
      - {dispensable: false, model_name: OpenRobotics/Chair, name: OpenRobotics/Chair, static: true, x: 374.387, y: 644.167, yaw: 0.588, z: 0}
      - {dispensable: false, model_name: OpenRobotics/Chair, name: OpenRobotics/Chair, static: true, x: 483.649, y: 704.804, yaw: -2.7744, z: 0}
      - {dispensable: false, model_name: OpenRobotics/Chair, name: OpenRobotics/Chair, static: true, x: 482.505, y: 654.4640000000001, yaw: -2.3562, z: 0}
      - {dispensable: false, model_name: OpenRobotics/Chair, name: OpenRobotics/Chair, static: true, x: 376.675, y: 707.665, yaw: 0, z: 0}
      - {dispensable: false, model_name: OpenRobotics/NormalBed, name: OpenRobotics/NormalBed, static: true, x: 61.018, y: 85.014, yaw: -1.5708, z: 0}
      - {dispensable: false, model_name: OpenRobotics/NormalBed, name: OpenRobotics/NormalBed, static: true, x: 134.114, y: 85.014, yaw: -1.5708, z: 0}
      - {dispensable: false, model_name: OpenRobotics/NormalBed, name: OpenRobotics/NormalBed, static: true, x: 353.859, y: 123.846, yaw: -0, z: 0}
      - {dispensable: false, model_name: OpenRobotics/LampAndStand, name: OpenRobotics/LampAndStand, static: true, x: 209.75, y: 47.06, yaw: 1.5708, z: 0}
      - {dispensable: false, model_name: OpenRobotics/LampAndStand, name: OpenRobotics/LampAndStand, static: true, x: 304.741, y: 68.032, yaw: 1.5708, z: 0}
      - {dispensable: false, model_name: OpenRobotics/LampAndStand, name: OpenRobotics/LampAndStand, static: true, x: 65.413, y: 729.269, yaw: 1.5708, z: 0}
      - {dispensable: false, model_name: OpenRobotics/BathroomSink, name: OpenRobotics/BathroomSink, static: true, x: 574.91, y: 183.995, yaw: 3.0916, z: 0.5}
      - {dispensable: false, model_name: OpenRobotics/Toilet, name: OpenRobotics/Toilet, static: true, x: 576.144, y: 76.66800000000001, yaw: -1.5708, z: 0}
      - {dispensable: false, model_name: OpenRobotics/MaleVisitorSit, name: OpenRobotics/MaleVisitorSit, static: true, x: 76.51600000000001, y: 674.9880000000001, yaw: 1.5708, z: 0}
      - {dispensable: false, model_name: OpenRobotics/VisitorKidSit, name: OpenRobotics/VisitorKidSit, static: true, x: 185.077, y: 708.297, yaw: 3.1416, z: 0}
      - {dispensable: false, model_name: OpenRobotics/AdjTable, name: OpenRobotics/AdjTable, static: true, x: 475.212, y: 75.00700000000001, yaw: 0, z: 0}
      - {dispensable: false, model_name: OpenRobotics/MonitorAndKeyboard, name: OpenRobotics/MonitorAndKeyboard, static: true, x: 138.599, y: 477.357, yaw: 1.5708, z: 0.64}
      - {dispensable: false, model_name: OpenRobotics/MetalCabinet, name: OpenRobotics/MetalCabinet, static: true, x: 570, y: 250, yaw: -1.5708, z: 0}
      - {dispensable: false, model_name: OpenRobotics/TeleportDispenser, name: coke_dispenser, static: true, x: 452.797, y: 329.132, yaw: 1.5708, z: 0.751}
      - {dispensable: false, model_name: OpenRobotics/Coke, name: Coke, static: false, x: 452.753, y: 328.915, yaw: 1.5708, z: 0.751}
      - {dispensable: false, model_name: OpenRobotics/TeleportIngestor, name: coke_ingestor_family_table, static: true, x: 157.696, y: 637.547, yaw: 1.5708, z: 0.375}
      - {dispensable: false, model_name: OpenRobotics/Cafe table, name: OpenRobotics/Cafe table, static: true, x: 429.304, y: 652.748, yaw: 1.5708, z: 0}
      - {dispensable: false, model_name: OpenRobotics/Cafe table, name: OpenRobotics/Cafe table, static: true, x: 429.304, y: 712.813, yaw: 1.5708, z: 0}
      - {dispensable: false, model_name: OpenRobotics/TeleportIngestor, name: coke_ingestor_dining_table, static: true, x: 428.566, y: 645.3339999999999, yaw: 1.5708, z: 0.777}
      - {dispensable: false, model_name: OpenRobotics/TeleportIngestor, name: coke_ingestor_bedroom_1, static: true, x: 244.556, y: 48.886, yaw: 1.5708, z: 0.64}
      - {dispensable: false, model_name: OpenRobotics/TeleportIngestor, name: coke_ingestor_bedroom_2, static: true, x: 451.879, y: 83.94799999999999, yaw: 1.5708, z: 0.805}
      - {dispensable: false, model_name: OpenRobotics/Drawer, name: OpenRobotics/Drawer, static: true, x: 124.921, y: 480.796, yaw: -0, z: 0}
      - {dispensable: false, model_name: OpenRobotics/Drawer, name: OpenRobotics/Drawer, static: true, x: 152.076, y: 480.726, yaw: 0, z: 0}
    vertices:
      - [16.799, 120.244, 0, ""]
      - [16.799, 10.155, 0, ""]
      - [277.894, 10.155, 0, ""]
      - [277.894, 225.462, 0, ""]
      - [267.665, 235.691, 0, ""]
      - [16.799, 453.969, 0, ""]
      - [237.162, 453.969, 0, ""]
      - [237.162, 400.44, 0, ""]
      - [17.746, 336.311, 0, ""]
      - [236.632, 336.311, 0, ""]
      - [236.632, 343.201, 0, ""]
      - [236.632, 311.401, 0, ""]
      - [215.433, 288.082, 0, ""]
      - [185.753, 288.082, 0, ""]
      - [225.502, 277.482, 0, ""]
      - [17.746, 287.022, 0, ""]
      - [50.075, 287.022, 0, ""]
      - [286.981, 234.023, 0, ""]
      - [16.559, 884.103, 0, ""]
      - [537.62, 884.103, 0, ""]
      - [16.799, 774.886, 0, ""]
      - [240.416, 774.886, 0, ""]
      - [314.169, 774.886, 0, ""]
      - [538.302, 774.886, 0, ""]
      - [538.302, 675.272, 0, ""]
      - [538.302, 560.332, 0, ""]
      - [538.302, 454.012, 0, ""]
      - [538.302, 405.163, 0, ""]
      - [701.133, 454.012, 0, ""]
      - [701.133, 192.524, 0, ""]
      - [688.681, 192.524, 0, ""]
      - [537.3440000000001, 340.03, 0, ""]
      - [537.3440000000001, 311.295, 0, ""]
      - [596.729, 311.295, 0, ""]
      - [596.729, 191.566, 0, ""]
      - [537.3440000000001, 191.566, 0, ""]
      - [537.3440000000001, 227.964, 0, ""]
      - [630.254, 191.566, 0, ""]
      - [537.3440000000001, 150.38, 0, ""]
      - [537.3440000000001, 91.952, 0, ""]
      - [537.3440000000001, 41.187, 0, ""]
      - [278.729, 41.187, 0, ""]
      - [616.8440000000001, 41.187, 0, ""]
      - [616.8440000000001, 193.482, 0, ""]
      - [327.579, 454.012, 0, ""]
      - [317.042, 454.012, 0, ""]
      - [317.042, 311.295, 0, ""]
      - [340.988, 288.307, 0, ""]
      - [538.302, 288.307, 0, ""]
      - [538.302, 277.771, 0, ""]
      - [327.579, 274.898, 0, ""]
      - [450.342, 388.613, 0, kitchen, {is_charger: [4, false], is_holding_point: [4, true], is_parking_spot: [4, false]}]
      - [449.66, 522.6799999999999, 0, ""]
      - [278.885, 521.713, 0, "", {is_charger: [4, false], is_holding_point: [4, false], is_parking_spot: [4, false]}]
      - [278.971, 636.1319999999999, 0, ""]
      - [212.733, 636.552, 0, family_table, {is_holding_point: [4, true], is_parking_spot: [4, false]}]
      - [450.342, 589.269, 0, dining_table, {is_holding_point: [4, true], is_parking_spot: [4, false]}]
      - [278.971, 371.412, 0, ""]
      - [278.971, 286.579, 0, ""]
      - [180.256, 191.46, 0, ""]
      - [231.423, 122.019, 0, bedroom_1, {is_holding_point: [4, true], is_parking_spot: [4, false]}]
      - [372.133, 191.003, 0, ""]
      - [486.346, 191.917, 0, ""]
      - [486.803, 133.897, 0, bedroom_2, {is_holding_point: [4, true], is_parking_spot: [4, false]}]
      - [502.509, 522.922, 0, tinyRobot_charger, {is_charger: [4, true], is_holding_point: [4, true], is_parking_spot: [4, true], spawn_robot_name: [1, tinyRobot], spawn_robot_type: [1, TinyRobot]}]
    walls:
      - [0, 1, {alpha: [3, 1], texture_height: [3, 2.5], texture_name: [1, default], texture_scale: [3, 1], texture_width: [3, 1]}]
      - [1, 2, {alpha: [3, 1], texture_height: [3, 2.5], texture_name: [1, default], texture_scale: [3, 1], texture_width: [3, 1]}]
      - [2, 3, {alpha: [3, 1], texture_height: [3, 2.5], texture_name: [1, default], texture_scale: [3, 1], texture_width: [3, 1]}]
      - [3, 4, {alpha: [3, 1], texture_height: [3, 2.5], texture_name: [1, default], texture_scale: [3, 1], texture_width: [3, 1]}]
      - [0, 5, {alpha: [3, 1], texture_height: [3, 2.5], texture_name: [1, default], texture_scale: [3, 1], texture_width: [3, 1]}]
      - [5, 6, {alpha: [3, 1], texture_height: [3, 2.5], texture_name: [1, default], texture_scale: [3, 1], texture_width: [3, 1]}]
      - [6, 7, {alpha: [3, 1], texture_height: [3, 2.5], texture_name: [1, default], texture_scale: [3, 1], texture_width: [3, 1]}]
      - [8, 9, {alpha: [3, 1], texture_height: [3, 2.5], texture_name: [1, default], texture_scale: [3, 1], texture_width: [3, 1]}]
      - [9, 10, {alpha: [3, 1], texture_height: [3, 2.5], texture_name: [1, default], texture_scale: [3, 1], texture_width: [3, 1]}]
      - [9, 11, {alpha: [3, 1], texture_height: [3, 2.5], texture_name: [1, default], texture_scale: [3, 1], texture_width: [3, 1]}]
      - [11, 12, {alpha: [3, 1], texture_height: [3, 2.5], texture_name: [1, default], texture_scale: [3, 1], texture_width: [3, 1]}]
      - [12, 13, {alpha: [3, 1], texture_height: [3, 2.5], texture_name: [1, default], texture_scale: [3, 1], texture_width: [3, 1]}]
      - [12, 14, {alpha: [3, 1], texture_height: [3, 2.5], texture_name: [1, default], texture_scale: [3, 1], texture_width: [3, 1]}]
      - [15, 16, {alpha: [3, 1], texture_height: [3, 2.5], texture_name: [1, default], texture_scale: [3, 1], texture_width: [3, 1]}]
      - [3, 17, {alpha: [3, 1], texture_height: [3, 2.5], texture_name: [1, default], texture_scale: [3, 1], texture_width: [3, 1]}]
      - [5, 20, {alpha: [3, 1], texture_height: [3, 2.5], texture_name: [1, default], texture_scale: [3, 1], texture_width: [3, 1]}]
      - [20, 21, {alpha: [3, 1], texture_height: [3, 2.5], texture_name: [1, default], texture_scale: [3, 1], texture_width: [3, 1]}]
      - [22, 23, {alpha: [3, 1], texture_height: [3, 2.5], texture_name: [1, default], texture_scale: [3, 1], texture_width: [3, 1]}]
      - [23, 24, {alpha: [3, 1], texture_height: [3, 2.5], texture_name: [1, default], texture_scale: [3, 1], texture_width: [3, 1]}]
      - [25, 26, {alpha: [3, 1], texture_height: [3, 2.5], texture_name: [1, default], texture_scale: [3, 1], texture_width: [3, 1]}]
      - [26, 27, {alpha: [3, 1], texture_height: [3, 2.5], texture_name: [1, default], texture_scale: [3, 1], texture_width: [3, 1]}]
      - [26, 28, {alpha: [3, 1], texture_height: [3, 2.5], texture_name: [1, default], texture_scale: [3, 1], texture_width: [3, 1]}]
      - [28, 29, {alpha: [3, 1], texture_height: [3, 2.5], texture_name: [1, default], texture_scale: [3, 1], texture_width: [3, 1]}]
      - [29, 30, {alpha: [3, 1], texture_height: [3, 2.5], texture_name: [1, default], texture_scale: [3, 1], texture_width: [3, 1]}]
      - [31, 32, {alpha: [3, 1], texture_height: [3, 2.5], texture_name: [1, default], texture_scale: [3, 1], texture_width: [3, 1]}]
      - [32, 33, {alpha: [3, 1], texture_height: [3, 2.5], texture_name: [1, default], texture_scale: [3, 1], texture_width: [3, 1]}]
      - [33, 34, {alpha: [3, 1], texture_height: [3, 2.5], texture_name: [1, default], texture_scale: [3, 1], texture_width: [3, 1]}]
      - [34, 35, {alpha: [3, 1], texture_height: [3, 2.5], texture_name: [1, default], texture_scale: [3, 1], texture_width: [3, 1]}]
      - [35, 36, {alpha: [3, 1], texture_height: [3, 2.5], texture_name: [1, default], texture_scale: [3, 1], texture_width: [3, 1]}]
      - [34, 37, {alpha: [3, 1], texture_height: [3, 2.5], texture_name: [1, default], texture_scale: [3, 1], texture_width: [3, 1]}]
      - [35, 38, {alpha: [3, 1], texture_height: [3, 2.5], texture_name: [1, default], texture_scale: [3, 1], texture_width: [3, 1]}]
      - [39, 40, {alpha: [3, 1], texture_height: [3, 2.5], texture_name: [1, default], texture_scale: [3, 1], texture_width: [3, 1]}]
      - [40, 41, {alpha: [3, 1], texture_height: [3, 2.5], texture_name: [1, default], texture_scale: [3, 1], texture_width: [3, 1]}]
      - [40, 42, {alpha: [3, 1], texture_height: [3, 2.5], texture_name: [1, default], texture_scale: [3, 1], texture_width: [3, 1]}]
      - [42, 43, {alpha: [3, 1], texture_height: [3, 2.5], texture_name: [1, default], texture_scale: [3, 1], texture_width: [3, 1]}]
      - [44, 45, {alpha: [3, 1], texture_height: [3, 2.5], texture_name: [1, default], texture_scale: [3, 1], texture_width: [3, 1]}]
      - [45, 46, {alpha: [3, 1], texture_height: [3, 2.5], texture_name: [1, default], texture_scale: [3, 1], texture_width: [3, 1]}]
      - [46, 47, {alpha: [3, 1], texture_height: [3, 2.5], texture_name: [1, default], texture_scale: [3, 1], texture_width: [3, 1]}]
      - [47, 48, {alpha: [3, 1], texture_height: [3, 2.5], texture_name: [1, default], texture_scale: [3, 1], texture_width: [3, 1]}]
      - [48, 49, {alpha: [3, 1], texture_height: [3, 2.5], texture_name: [1, default], texture_scale: [3, 1], texture_width: [3, 1]}]
      - [48, 32, {alpha: [3, 1], texture_height: [3, 2.5], texture_name: [1, default], texture_scale: [3, 1], texture_width: [3, 1]}]
      - [47, 50, {alpha: [3, 1], texture_height: [3, 2.5], texture_name: [1, default], texture_scale: [3, 1], texture_width: [3, 1]}]
lifts: {}
name: home_world

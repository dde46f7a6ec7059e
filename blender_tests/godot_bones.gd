extends SceneTree
# Run by test_files_blender.py in a Godot 3 project: loads res://hero.glb (imported by the
# editor), plays its one animation and prints, at every frame of res://sample.cfg
# ([sample] fps, first, last), every bone's global position in Godot's axes (Y up, metres):
#   ANIM <name> <length s>
#   BONE <frame> <bone> <x> <y> <z>


func _find(node, cls):
	if node.is_class(cls):
		return node
	for child in node.get_children():
		var found = _find(child, cls)
		if found != null:
			return found
	return null


func _init():
	var cfg = ConfigFile.new()
	var packed = load("res://hero.glb")
	if cfg.load("res://sample.cfg") != OK or packed == null:
		print("ERROR res://sample.cfg or res://hero.glb could not be loaded")
		quit(1)
		return
	var scene = packed.instance()
	get_root().add_child(scene)
	var player = _find(scene, "AnimationPlayer")
	var skeleton = _find(scene, "Skeleton")
	if player == null or skeleton == null or player.get_animation_list().size() != 1:
		print("ERROR no Skeleton, no AnimationPlayer or not one animation in res://hero.glb")
		quit(1)
		return
	var name = player.get_animation_list()[0]
	print("ANIM %s %.6f" % [name, player.get_animation(name).length])
	player.play(name)
	var fps = float(cfg.get_value("sample", "fps"))
	for frame in range(int(cfg.get_value("sample", "first")), int(cfg.get_value("sample", "last")) + 1):
		player.seek(frame / fps, true)
		for i in range(skeleton.get_bone_count()):
			var p = (skeleton.global_transform * skeleton.get_bone_global_pose(i)).origin
			print("BONE %d %s %.7f %.7f %.7f" % [frame, skeleton.get_bone_name(i), p.x, p.y, p.z])
	quit(0)

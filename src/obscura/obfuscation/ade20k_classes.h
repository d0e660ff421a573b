#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace obscura {

// The 150 ADE20K scene-parsing classes (SceneParsing objectInfo150 order), as label maps
// from Mask2Former / mmsegmentation ADE20K models number them: 0 = wall, 1 = building,
// ..., 149 = flag. Names use '_' for spaces and the first synonym only ("screen" is
// "screen, silver screen", "television_receiver" is "television receiver, tv, ...").
const std::vector<std::string>& ade20k_class_names();
// Index of a name, or -1.
int ade20k_class_index(std::string_view name);

// The privacy classes of the paper's easy-anon setup (supplementary "Implementation
// details"), as ADE20K names: animal, person, car, boat, bus, truck, airplane, van, ship,
// minibike, bicycle, painting, mirror, signboard, book, computer, television_receiver,
// poster, screen, crt_screen, monitor, bulletin_board, clock, flag.
const std::vector<std::string>& paper_privacy_classes();

}  // namespace obscura

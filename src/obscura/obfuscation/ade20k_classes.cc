#include "obscura/obfuscation/ade20k_classes.h"

#include <algorithm>

namespace obscura {

const std::vector<std::string>& ade20k_class_names() {
  static const std::vector<std::string> names = {
      "wall", "building", "sky", "floor", "tree", "ceiling", "road", "bed", "windowpane", "grass",
      "cabinet", "sidewalk", "person", "earth", "door", "table", "mountain", "plant", "curtain", "chair",
      "car", "water", "painting", "sofa", "shelf", "house", "sea", "mirror", "rug", "field",
      "armchair", "seat", "fence", "desk", "rock", "wardrobe", "lamp", "bathtub", "railing", "cushion",
      "base", "box", "column", "signboard", "chest_of_drawers", "counter", "sand", "sink", "skyscraper",
      "fireplace", "refrigerator", "grandstand", "path", "stairs", "runway", "case", "pool_table",
      "pillow", "screen_door", "stairway", "river", "bridge", "bookcase", "blind", "coffee_table",
      "toilet", "flower", "book", "hill", "bench", "countertop", "stove", "palm", "kitchen_island",
      "computer", "swivel_chair", "boat", "bar", "arcade_machine", "hovel", "bus", "towel", "light",
      "truck", "tower", "chandelier", "awning", "streetlight", "booth", "television_receiver",
      "airplane", "dirt_track", "apparel", "pole", "land", "bannister", "escalator", "ottoman",
      "bottle", "buffet", "poster", "stage", "van", "ship", "fountain", "conveyer_belt", "canopy",
      "washer", "plaything", "swimming_pool", "stool", "barrel", "basket", "waterfall", "tent", "bag",
      "minibike", "cradle", "oven", "ball", "food", "step", "tank", "trade_name", "microwave", "pot",
      "animal", "bicycle", "lake", "dishwasher", "screen", "blanket", "sculpture", "hood", "sconce",
      "vase", "traffic_light", "tray", "ashcan", "fan", "pier", "crt_screen", "plate", "monitor",
      "bulletin_board", "shower", "radiator", "glass", "clock", "flag"};
  return names;
}

int ade20k_class_index(std::string_view name) {
  const auto& names = ade20k_class_names();
  const auto it = std::find(names.begin(), names.end(), name);
  return it == names.end() ? -1 : static_cast<int>(it - names.begin());
}

const std::vector<std::string>& paper_privacy_classes() {
  static const std::vector<std::string> classes = {
      "animal",   "person", "car",       "boat",   "bus",  "truck",    "airplane",
      "van",      "ship",   "minibike",  "bicycle", "painting", "mirror", "signboard",
      "book",     "computer", "television_receiver", "poster", "screen", "crt_screen",
      "monitor",  "bulletin_board", "clock", "flag"};
  return classes;
}

}  // namespace obscura

#pragma once
// The dataset card's view (dataset/card.h): one page with a sample of each split.
#include <string>

#include "fingertrack/io/manifest.h"
#include "fingertrack/view/page.h"

namespace fingertrack::view {

// One clip per split (train, val, test, those with sessions): `sample_s` seconds from the
// middle of the split's first session, anchored by the split's name (view.html#test).
ViewPage dataset_sample_page(const io::Manifest& manifest, double sample_s = 20.0);

// Writes DIR/view.html for the dataset folder DIR (its manifest.toml). Returns false, with
// the reason in *note, when it cannot (three.js missing, an unreadable session): the card is
// written without the link then.
bool write_dataset_view(const std::string& dir, std::string* note, const PageOptions& options = {});

}  // namespace fingertrack::view

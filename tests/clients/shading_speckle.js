// Compares the shading of two renders of one shape with the same camera and lights (render_gltf.js):
// a morph's last keyframe (A) against its target rendered alone (B). A map whose end frame has folded
// or sliver faces shows as speckles and streaks: isolated pixels or thin lines whose shade jumps from
// their neighbours' where B is smooth. A shape that is merely a little off (the end frame a fraction
// of a percent from B) moves silhouettes and shading edges by a pixel or two, which is no speckle.
//
// Usage: node shading_speckle.js [--threshold N] [--border N] [--radius N] A.png B.png
//        node shading_speckle.js [--threshold N] [--border N] [--radius N] --probe A.png
// Prints one JSON object:
//   inside             pixels compared: B's shape (not background) shrunk by --border pixels (default
//                      2, so silhouette shifts are not counted), where A is not background either
//   uncovered          share of B's shrunk shape where A shows background
//   meanAbsShadeDiff   mean |shade A - shade B| inside (shade: luma 0.299 R + 0.587 G + 0.114 B, 0-255)
//   shadeDiffShare     share of inside pixels whose shade differs from B's by more than --threshold
//   speckleShare       share of inside pixels where the shade difference D departs from the median
//                      of D over the pixel's 3 x 3 neighbourhood (inside pixels only) by more than
//                      --threshold: the high-frequency part of the difference. D at a pixel is A's
//                      shade minus the nearest shade of B within --radius pixels (default 1), so a
//                      line or edge that B draws a pixel away is no difference (an end frame a
//                      fraction of a percent off DST moves them so), and the median removes what
//                      remains of smooth, wide changes of shade; what is left are isolated pixels
//                      and thin lines of a shade B has nowhere near, which is what folded and
//                      sliver faces draw.
//   highFrequencyRms   root mean square of D minus that median, inside
//   speckleShareA / speckleShareB: the median high-pass share of A's and of B's own shade (how
//                      busy each picture is by itself)
// --threshold: shade levels of 255 (default 24). Exit 2 on bad usage or an unreadable picture.
// With --probe and one picture: the measure of that picture against itself, against itself moved by
// one pixel, and with speckles painted in (see probe()), for the tests.
'use strict';
const fs = require('fs');
const { decodePng } = require('./compare_png.js');

function luma(image) {
  const n = image.width * image.height;
  const shade = new Float64Array(n);
  const background = new Uint8Array(n);
  for (let p = 0; p < n; p++) {
    const r = image.rgb[3 * p], g = image.rgb[3 * p + 1], b = image.rgb[3 * p + 2];
    shade[p] = 0.299 * r + 0.587 * g + 0.114 * b;
    background[p] = r === 255 && g === 255 && b === 255 ? 1 : 0;
  }
  return { shade, background };
}

// Pixels of the shape farther than `border` pixels (square neighbourhood) from any background pixel
// or the picture's edge.
function shrunkShape(background, width, height, border) {
  const keep = new Uint8Array(width * height);
  for (let y = 0; y < height; y++) {
    for (let x = 0; x < width; x++) {
      if (background[y * width + x]) continue;
      let ok = x >= border && y >= border && x + border < width && y + border < height;
      for (let dy = -border; ok && dy <= border; dy++)
        for (let dx = -border; ok && dx <= border; dx++)
          if (background[(y + dy) * width + x + dx]) ok = false;
      keep[y * width + x] = ok ? 1 : 0;
    }
  }
  return keep;
}

// value[p] minus the median of value over p's 3 x 3 neighbourhood restricted to `mask`, for p in
// mask (0 elsewhere).
function highPass(value, mask, width, height) {
  const out = new Float64Array(width * height);
  const window = [];
  for (let y = 0; y < height; y++) {
    for (let x = 0; x < width; x++) {
      const p = y * width + x;
      if (!mask[p]) continue;
      window.length = 0;
      for (let dy = -1; dy <= 1; dy++) {
        for (let dx = -1; dx <= 1; dx++) {
          const xx = x + dx, yy = y + dy;
          if (xx < 0 || yy < 0 || xx >= width || yy >= height) continue;
          const q = yy * width + xx;
          if (mask[q]) window.push(value[q]);
        }
      }
      window.sort((a, b) => a - b);
      const m = window.length;
      const median = m % 2 ? window[(m - 1) / 2] : 0.5 * (window[m / 2 - 1] + window[m / 2]);
      out[p] = value[p] - median;
    }
  }
  return out;
}

// For p in mask: A's shade at p minus the shade of B closest to it among B's shape pixels within
// `radius` pixels (square neighbourhood; p itself when none), so that an edge B has a pixel away
// leaves no difference while a shade B has nowhere near does.
function nearestShadeDifference(la, lb, mask, width, height, radius) {
  const out = new Float64Array(width * height);
  for (let y = 0; y < height; y++) {
    for (let x = 0; x < width; x++) {
      const p = y * width + x;
      if (!mask[p]) continue;
      let best = la.shade[p] - lb.shade[p];
      for (let dy = -radius; dy <= radius; dy++) {
        for (let dx = -radius; dx <= radius; dx++) {
          const xx = x + dx, yy = y + dy;
          if (xx < 0 || yy < 0 || xx >= width || yy >= height) continue;
          const q = yy * width + xx;
          if (lb.background[q]) continue;
          const d = la.shade[p] - lb.shade[q];
          if (Math.abs(d) < Math.abs(best)) best = d;
        }
      }
      out[p] = best;
    }
  }
  return out;
}

function shadingSpeckle(a, b, threshold = 24, border = 2, radius = 1) {
  if (a.width !== b.width || a.height !== b.height)
    throw new Error(`sizes differ: ${a.width}x${a.height} vs ${b.width}x${b.height}`);
  const { width, height } = a;
  const la = luma(a), lb = luma(b);
  const shapeB = shrunkShape(lb.background, width, height, border);
  const inside = new Uint8Array(width * height);
  let shapeCount = 0, insideCount = 0, uncovered = 0;
  for (let p = 0; p < width * height; p++) {
    if (!shapeB[p]) continue;
    shapeCount++;
    if (la.background[p]) uncovered++;
    else {
      inside[p] = 1;
      insideCount++;
    }
  }
  const diff = new Float64Array(width * height);
  for (let p = 0; p < width * height; p++) if (inside[p]) diff[p] = la.shade[p] - lb.shade[p];
  const hp = highPass(nearestShadeDifference(la, lb, inside, width, height, radius), inside, width, height);
  const hpA = highPass(la.shade, inside, width, height), hpB = highPass(lb.shade, inside, width, height);
  let sumAbs = 0, over = 0, speckle = 0, speckleA = 0, speckleB = 0, sumSq = 0;
  for (let p = 0; p < width * height; p++) {
    if (!inside[p]) continue;
    sumAbs += Math.abs(diff[p]);
    if (Math.abs(diff[p]) > threshold) over++;
    if (Math.abs(hp[p]) > threshold) speckle++;
    if (Math.abs(hpA[p]) > threshold) speckleA++;
    if (Math.abs(hpB[p]) > threshold) speckleB++;
    sumSq += hp[p] * hp[p];
  }
  const share = (k) => (insideCount ? k / insideCount : 0);
  return {
    width, height, threshold, border, radius,
    inside: insideCount,
    uncovered: shapeCount ? uncovered / shapeCount : 0,
    meanAbsShadeDiff: share(sumAbs),
    shadeDiffShare: share(over),
    speckleShare: share(speckle),
    highFrequencyRms: Math.sqrt(share(sumSq)),
    speckleShareA: share(speckleA),
    speckleShareB: share(speckleB),
  };
}

// The measure on pictures made from one render, for a test that it measures what it claims:
// the render against itself; against itself moved right by one pixel (every silhouette and shading
// edge moved, as an end a little off DST moves them); and with 2% of its shape's pixels, isolated
// on a regular pattern, darkened by 120 levels (speckles).
function probe(image, threshold, border, radius) {
  const { width, height } = image;
  const shifted = { width, height, rgb: Buffer.alloc(image.rgb.length, 255) };
  for (let y = 0; y < height; y++)
    for (let x = 1; x < width; x++)
      for (let c = 0; c < 3; c++) shifted.rgb[3 * (y * width + x) + c] = image.rgb[3 * (y * width + x - 1) + c];
  const speckled = { width, height, rgb: Buffer.from(image.rgb) };
  let darkened = 0, shape = 0;
  for (let y = 0; y < height; y++) {
    for (let x = 0; x < width; x++) {
      const p = y * width + x;
      const white = image.rgb[3 * p] === 255 && image.rgb[3 * p + 1] === 255 && image.rgb[3 * p + 2] === 255;
      if (white) continue;
      shape++;
      if ((7 * x + 13 * y) % 50 !== 0) continue;
      darkened++;
      for (let c = 0; c < 3; c++) speckled.rgb[3 * p + c] = Math.max(0, image.rgb[3 * p + c] - 120);
    }
  }
  return {
    identical: shadingSpeckle(image, image, threshold, border, radius),
    shifted: shadingSpeckle(shifted, image, threshold, border, radius),
    speckled: shadingSpeckle(speckled, image, threshold, border, radius),
    darkenedShare: shape ? darkened / shape : 0,
  };
}

module.exports = { shadingSpeckle, probe };

if (require.main === module) {
  const args = process.argv.slice(2);
  let threshold = 24, border = 2, radius = 1, probing = false;
  while (args.length && args[0].startsWith('--')) {
    const option = args.shift();
    if (option === '--probe') {
      probing = true;
      continue;
    }
    const value = Number(args.shift());
    if (option === '--threshold') threshold = value;
    else if (option === '--border') border = value;
    else if (option === '--radius') radius = value;
    else threshold = NaN;
  }
  if (args.length !== (probing ? 1 : 2) || !(threshold >= 0 && threshold <= 255) ||
      !(Number.isInteger(border) && border >= 0) || !(Number.isInteger(radius) && radius >= 0)) {
    console.error('usage: node shading_speckle.js [--threshold N] [--border N] [--radius N] A.png B.png\n' +
                  '       node shading_speckle.js [--threshold N] [--border N] [--radius N] --probe A.png');
    process.exit(2);
  }
  try {
    const images = args.map((f) => decodePng(fs.readFileSync(f)));
    const result = probing ? probe(images[0], threshold, border, radius)
                           : shadingSpeckle(images[0], images[1], threshold, border, radius);
    console.log(JSON.stringify(result));
  } catch (e) {
    console.error(`shading_speckle: ${e && e.message ? e.message : e}`);
    process.exit(2);
  }
}

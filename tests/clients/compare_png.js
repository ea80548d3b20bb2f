// Compares two PNGs of the same size pixel by pixel and prints JSON
//   {width, height, tolerance, differentPixels, fraction, meanAbsDiff, maxAbsDiff, nonWhiteA,
//    nonWhiteB, shapeFraction, silhouettePixels, silhouetteFraction}
// differentPixels: pixels where some RGB channel differs by more than the tolerance (default 0:
// any difference); fraction: differentPixels / all pixels; meanAbsDiff: mean |a - b| over all RGB
// channels of all pixels (0..255); maxAbsDiff: the largest; nonWhiteA/B: pixels not pure white in
// each (the renders have a white background); shapeFraction: differentPixels / pixels non-white in
// either (how much of the drawn shape changed); silhouettePixels: pixels white in one picture and
// not in the other (outline changes only, blind to shading); silhouetteFraction: that / all pixels.
// The caller applies a threshold. Exit 0 when both decode and have the same size, 2 otherwise.
// Usage: node compare_png.js [--tolerance N] A.png B.png
// Also a module: decodePng(buffer) -> {width, height, rgb} (8-bit RGB, any alpha composited over
// white), countNonWhite(image), comparePng(a, b, tolerance).
//
// The decoder covers what Chromium writes (screenshots and canvas.toDataURL): 8-bit greyscale,
// RGB, palette, grey+alpha or RGBA, non-interlaced, with Node's zlib for the inflate step.
'use strict';
const fs = require('fs');
const zlib = require('zlib');

const SIGNATURE = Buffer.from([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a]);

function decodePng(buffer) {
  if (buffer.length < 8 || !buffer.subarray(0, 8).equals(SIGNATURE)) throw new Error('not a PNG');
  let width = 0, height = 0, depth = 0, colorType = 0, interlace = 0, palette = null, trns = null;
  const idat = [];
  for (let pos = 8; pos + 8 <= buffer.length;) {
    const length = buffer.readUInt32BE(pos);
    const type = buffer.toString('latin1', pos + 4, pos + 8);
    const data = buffer.subarray(pos + 8, pos + 8 + length);
    pos += 12 + length;  // length, type, data, CRC
    if (type === 'IHDR') {
      width = data.readUInt32BE(0);
      height = data.readUInt32BE(4);
      depth = data[8];
      colorType = data[9];
      interlace = data[12];
    } else if (type === 'PLTE') palette = data;
    else if (type === 'tRNS') trns = data;
    else if (type === 'IDAT') idat.push(data);
    else if (type === 'IEND') break;
  }
  const channels = { 0: 1, 2: 3, 3: 1, 4: 2, 6: 4 }[colorType];
  if (!width || !height || depth !== 8 || !channels || interlace !== 0)
    throw new Error(`unsupported PNG (depth ${depth}, colour type ${colorType}, ` +
                    `interlace ${interlace})`);
  if (colorType === 3 && !palette) throw new Error('palette PNG without PLTE');
  const raw = zlib.inflateSync(Buffer.concat(idat));
  const stride = width * channels;
  if (raw.length < height * (stride + 1)) throw new Error('truncated PNG data');

  // Undo the per-row filters (PNG spec section 9) in place into `pixels`.
  const pixels = Buffer.alloc(height * stride);
  for (let y = 0; y < height; y++) {
    const filter = raw[y * (stride + 1)];
    const src = y * (stride + 1) + 1;
    const row = y * stride;
    const prev = row - stride;
    for (let i = 0; i < stride; i++) {
      const x = raw[src + i];
      const a = i >= channels ? pixels[row + i - channels] : 0;
      const b = y > 0 ? pixels[prev + i] : 0;
      const c = i >= channels && y > 0 ? pixels[prev + i - channels] : 0;
      let v;
      switch (filter) {
        case 0: v = x; break;
        case 1: v = x + a; break;
        case 2: v = x + b; break;
        case 3: v = x + ((a + b) >> 1); break;
        case 4: {
          const p = a + b - c, pa = Math.abs(p - a), pb = Math.abs(p - b), pc = Math.abs(p - c);
          v = x + (pa <= pb && pa <= pc ? a : pb <= pc ? b : c);
          break;
        }
        default: throw new Error(`bad PNG filter ${filter}`);
      }
      pixels[row + i] = v & 0xff;
    }
  }

  // To 8-bit RGB, compositing any alpha over white (the renders' background).
  const rgb = Buffer.alloc(width * height * 3);
  for (let p = 0; p < width * height; p++) {
    let r, g, b, alpha = 255;
    const s = p * channels;
    if (colorType === 0) r = g = b = pixels[s];
    else if (colorType === 4) { r = g = b = pixels[s]; alpha = pixels[s + 1]; }
    else if (colorType === 2) { r = pixels[s]; g = pixels[s + 1]; b = pixels[s + 2]; }
    else if (colorType === 6) {
      r = pixels[s]; g = pixels[s + 1]; b = pixels[s + 2]; alpha = pixels[s + 3];
    } else {
      const k = pixels[s];
      r = palette[3 * k]; g = palette[3 * k + 1]; b = palette[3 * k + 2];
      if (trns && k < trns.length) alpha = trns[k];
    }
    const over = (v) => Math.round((v * alpha + 255 * (255 - alpha)) / 255);
    rgb[3 * p] = over(r); rgb[3 * p + 1] = over(g); rgb[3 * p + 2] = over(b);
  }
  return { width, height, rgb };
}

function isWhite(rgb, p) {
  return rgb[3 * p] === 255 && rgb[3 * p + 1] === 255 && rgb[3 * p + 2] === 255;
}

function countNonWhite(image) {
  let n = 0;
  for (let p = 0; p < image.width * image.height; p++) if (!isWhite(image.rgb, p)) n++;
  return n;
}

function comparePng(a, b, tolerance = 0) {
  if (a.width !== b.width || a.height !== b.height)
    throw new Error(`sizes differ: ${a.width}x${a.height} vs ${b.width}x${b.height}`);
  const count = a.width * a.height;
  let different = 0, sum = 0, max = 0, shape = 0, silhouette = 0;
  for (let p = 0; p < count; p++) {
    let differs = false;
    for (let c = 0; c < 3; c++) {
      const d = Math.abs(a.rgb[3 * p + c] - b.rgb[3 * p + c]);
      sum += d;
      if (d > max) max = d;
      if (d > tolerance) differs = true;
    }
    if (differs) different++;
    const whiteA = isWhite(a.rgb, p), whiteB = isWhite(b.rgb, p);
    if (!whiteA || !whiteB) shape++;
    if (whiteA !== whiteB) silhouette++;
  }
  return {
    width: a.width,
    height: a.height,
    tolerance,
    differentPixels: different,
    fraction: different / count,
    meanAbsDiff: sum / (3 * count),
    maxAbsDiff: max,
    nonWhiteA: countNonWhite(a),
    nonWhiteB: countNonWhite(b),
    shapeFraction: shape ? different / shape : 0,
    silhouettePixels: silhouette,
    silhouetteFraction: silhouette / count,
  };
}

module.exports = { decodePng, countNonWhite, comparePng };

if (require.main === module) {
  const args = process.argv.slice(2);
  let tolerance = 0;
  if (args[0] === '--tolerance') {
    tolerance = Number(args[1]);
    args.splice(0, 2);
  }
  if (args.length !== 2 || !(tolerance >= 0 && tolerance <= 255)) {
    console.error('usage: node compare_png.js [--tolerance N] A.png B.png');
    process.exit(2);
  }
  try {
    const [a, b] = args.map((f) => decodePng(fs.readFileSync(f)));
    console.log(JSON.stringify(comparePng(a, b, tolerance)));
  } catch (e) {
    console.error(`compare_png: ${e && e.message ? e.message : e}`);
    process.exit(2);
  }
}

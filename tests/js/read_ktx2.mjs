// Reads fogmap's KTX2 cubes with ktx-parse (an independent reader) and
// checks them: the RGBA16F file's container (format, faces, levels, the
// data format descriptor, key/values) and that its texels equal the
// RGBA32F file's rounded to half, level by level, face by face.
//   node read_ktx2.mjs HALF.ktx2 FLOAT.ktx2 LEVELS ROUGHNESS...
// Exits 1 with a message at the first difference.
import { readFileSync } from 'node:fs';
import { read } from 'ktx-parse';

const [halfPath, floatPath, levelsArg, ...roughness] = process.argv.slice(2);
const fail = (message) => { console.error(`read_ktx2: ${message}`); process.exit(1); };
// ktx-parse gives the values of keys it does not know as bytes (with their NUL).
const text = (v) => (typeof v === 'string' ? v : new TextDecoder().decode(v ?? new Uint8Array())).replace(/\0$/, '');
const half = read(new Uint8Array(readFileSync(halfPath)));
const full = read(new Uint8Array(readFileSync(floatPath)));

// VK_FORMAT_R16G16B16A16_SFLOAT = 97, VK_FORMAT_R32G32B32A32_SFLOAT = 109.
if (half.vkFormat !== 97) fail(`${halfPath}: vkFormat ${half.vkFormat}, not 97`);
if (full.vkFormat !== 109) fail(`${floatPath}: vkFormat ${full.vkFormat}, not 109`);
for (const [name, k] of [[halfPath, half], [floatPath, full]]) {
  if (k.faceCount !== 6) fail(`${name}: ${k.faceCount} faces`);
  if (k.levels.length !== Number(levelsArg)) fail(`${name}: ${k.levels.length} levels, not ${levelsArg}`);
  if (k.pixelWidth !== k.pixelHeight) fail(`${name}: faces not square`);
  const dfd = k.dataFormatDescriptor[0];
  if (dfd.colorModel !== 1 || dfd.transferFunction !== 1 || dfd.samples.length !== 4) fail(`${name}: data format descriptor is not linear RGBA`);
  if (!text(k.keyValue['KTXwriter']).startsWith('fogmap')) fail(`${name}: KTXwriter is '${text(k.keyValue['KTXwriter'])}'`);
}
if (roughness.length && text(half.keyValue['fogmap:roughness']) !== roughness.join(' ')) fail(`fogmap:roughness is '${text(half.keyValue['fogmap:roughness'])}', not '${roughness.join(' ')}'`);

// binary16 to number.
const toFloat = (h) => {
  const s = h & 0x8000 ? -1 : 1, e = (h >> 10) & 0x1f, m = h & 0x3ff;
  if (e === 0) return s * m * 2 ** -24;
  if (e === 31) return m ? NaN : s * Infinity;
  return s * (1 + m / 1024) * 2 ** (e - 15);
};
let texels = 0;
for (let level = 0; level < half.levels.length; ++level) {
  const size = Math.max(1, half.pixelWidth >> level);
  const h = half.levels[level].levelData, f = full.levels[level].levelData;
  const hv = new DataView(h.buffer, h.byteOffset, h.byteLength), fv = new DataView(f.buffer, f.byteOffset, f.byteLength);
  if (h.byteLength !== 6 * size * size * 8 || f.byteLength !== 6 * size * size * 16) fail(`level ${level}: ${h.byteLength} and ${f.byteLength} bytes for ${size}x${size}x6`);
  for (let t = 0; t < 6 * size * size; ++t)
    for (let c = 0; c < 4; ++c) {
      const a = toFloat(hv.getUint16(8 * t + 2 * c, true)), b = fv.getFloat32(16 * t + 4 * c, true);
      // Half keeps 11 significant bits: within 2^-11 of the value (or 2^-24 near 0).
      if (!(Math.abs(a - b) <= Math.max(Math.abs(b) * 2 ** -11, 2 ** -24))) {
        const face = Math.floor(t / (size * size)), j = Math.floor((t % (size * size)) / size), i = t % size;
        fail(`level ${level} face ${face} texel (${i}, ${j}) channel ${c}: half ${a}, float ${b}`);
      }
      ++texels;
    }
}
console.log(`read_ktx2: ${halfPath}: ${half.levels.length} levels of ${half.pixelWidth}^2 x 6, RGBA16F, ${texels} values equal to ${floatPath}'s`);
